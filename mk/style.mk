# SPDX-License-Identifier: Zlib
# Code shape (issue 16): no library function longer than 60 lines, no host function longer than
# 80 (signature to closing brace; data tables are not functions). tests/check_func_length.py.
STYLE_LIB_SRCS  := $(wildcard src/*.c)
# Host code: the host library, the tools, the examples, the 3-D face, the editor glue, bench,
# the table generator, the fuzz harnesses. (Test harness programs under tests/ are not held to it.)
STYLE_HOST_SRCS := $(wildcard host/*.c tools/*.c tools/pepfap/*.c examples/*/*.c face3d/*.c editor/*.c \
                     bench/*.c bench/*/*.c tables/*.c fuzz/*.c)

.PHONY: check-func-length
check-func-length:
	@python3 tests/check_func_length.py 60 $(STYLE_LIB_SRCS)
	@python3 tests/check_func_length.py 80 $(STYLE_HOST_SRCS)
	@echo "check-func-length: no function in src/ over 60 lines, none in the host code over 80"

# The checker itself: a 60-line function passes the limit 60, a 61-line one fails it.
.PHONY: check-func-length-selftest
check-func-length-selftest:
	@mkdir -p $(BUILD)/style
	@python3 -c "import sys; n=int(sys.argv[1]); print('static int f(int x)\n{\n' + '    x++;\n' * (n - 4) + '    return x;\n}')" 60 > $(BUILD)/style/f60.c
	@python3 -c "import sys; n=int(sys.argv[1]); print('static int f(int x)\n{\n' + '    x++;\n' * (n - 4) + '    return x;\n}')" 61 > $(BUILD)/style/f61.c
	@python3 tests/check_func_length.py 60 $(BUILD)/style/f60.c
	@! python3 tests/check_func_length.py 60 $(BUILD)/style/f61.c >/dev/null
	@echo "check-func-length-selftest: 60 lines pass, 61 fail"
check-func-length: check-func-length-selftest

TEST_TARGETS += check-func-length
