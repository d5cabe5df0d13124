# SPDX-License-Identifier: Zlib
# User presets in tables/expressions.csv (issue 7): the generator's checks on expression rows, and
# a 9th row rebuilt into the tool and the library in a scratch copy of the tree.
.PHONY: test-presets
test-presets: $(GEN_TABLES) $(TOOL)
	bash tests/tables/test_presets.sh $(GEN_TABLES)

TEST_TARGETS += test-presets
