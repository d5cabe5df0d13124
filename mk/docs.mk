# SPDX-License-Identifier: Zlib
# The README's code example must compile against the current API.
.PHONY: check-readme
check-readme:
	@bash scripts/readme_example.sh $(BUILD)/readme
TEST_TARGETS += check-readme
