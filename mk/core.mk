# SPDX-License-Identifier: Zlib
# Core (issue 2): table generation and its CI check.
#
# tables/*.csv --(tables/gen_tables.c, a host C program)--> src/pepfap_tables.c + src/pepfap_tables.h
#                                                            + include/pepfap_expression_names.h (public)
# The generated files are committed. `make` regenerates them when a CSV or the generator changes
# (the generator rewrites a file only if its content changed); `check-tables` (part of make test)
# regenerates into build/ and fails if that differs from what is committed in src/.

GEN_CC      ?= cc
GEN_TABLES  := $(BUILD)/gen/gen_tables
TABLE_CSVS  := $(sort $(wildcard tables/*.csv))
TABLES_GEN  := src/pepfap_tables.c src/pepfap_tables.h include/pepfap_expression_names.h

$(GEN_TABLES): tables/gen_tables.c
	@mkdir -p $(dir $@)
	$(GEN_CC) -std=c99 $(WARN) -O1 -o $@ $<

# Only the top-level make regenerates: `make test` runs the sanitizer build (SAN=1) as a parallel
# sub-make, and two generators must not race on src/.
ifneq ($(SAN),1)
$(TABLES_GEN) &: $(TABLE_CSVS) tables/gen_tables.c | $(GEN_TABLES)
	$(GEN_TABLES) tables src include
	@touch $(TABLES_GEN)
endif

.PHONY: check-tables tables
tables: $(TABLES_GEN)

check-tables: $(GEN_TABLES)
	@rm -rf $(BUILD)/check-tables && mkdir -p $(BUILD)/check-tables
	$(GEN_TABLES) tables $(BUILD)/check-tables
	@for f in src/pepfap_tables.c src/pepfap_tables.h include/pepfap_expression_names.h; do \
	  cmp -s $(BUILD)/check-tables/$${f#*/} $$f || { \
	    echo "check-tables: $$f differs from what tables/*.csv generate; run make and commit it"; \
	    diff -u $$f $(BUILD)/check-tables/$${f#*/} | head -20; exit 1; }; done
	@# CI runs `make all` first, which regenerates src/ from the CSV files: the check above then
	@# compares the generator with itself. So, when tables/ is as committed, the committed C
	@# must be what the committed CSV files generate (a CSV edit committed without its C fails).
	@if [ "$$(git rev-parse --show-toplevel 2>/dev/null)" = "$$(pwd -P)" ] && git cat-file -e HEAD:include/pepfap_expression_names.h 2>/dev/null; then \
	  if git diff --quiet HEAD -- tables/; then \
	    for f in src/pepfap_tables.c src/pepfap_tables.h include/pepfap_expression_names.h; do \
	      git show HEAD:$$f | cmp -s - $(BUILD)/check-tables/$${f#*/} || { \
	        echo "check-tables: the committed $$f is not what the committed tables/*.csv generate; run make and commit $$f"; \
	        exit 1; }; done; \
	    echo "check-tables: committed src/pepfap_tables.* and include/pepfap_expression_names.h match the committed tables/*.csv"; \
	  else echo "check-tables: tables/ has uncommitted edits: commit src/pepfap_tables.* with them"; fi; \
	else echo "check-tables: not a git checkout: committed C not compared"; fi
	@echo "check-tables: generated tables match tables/*.csv"
	@# a broken table must stop the generator: alpha > 1, an extreme beyond the FAP range, a
	@# negative extreme on unidirectional F3, a coupling chain, a PEP just above 1 (that would
	@# round to 1.0), a number too long for the parser, a FAP driven by a primary and its
	@# secondary (1.1 -> F19, the key of 2.1: the fitted ranges of compute_fit() would not be exact)
	@set -e; d=$(BUILD)/check-tables/bad; \
	for edit in 's/^3.2,-,13,1,1,/3.2,-,13,1.5,1,/;pep_alphas.csv' \
	            's/^1.1,L,33,270,/1.1,L,33,1801,/;pep_keys.csv' \
	            's/^4.1,-,3,450,0,/4.1,-,3,450,-1,/;pep_keys.csv' \
	            's/^3.1,4.1,/3.4,4.1,/;coupling.csv' \
	            's/^1,joy,0.78,/1,joy,1.00001,/;expressions.csv' \
	            's/^1,joy,0.78,/1,joy,123456789012345678901234,/;expressions.csv' \
	            's/^1.1,L,31,0.6,0.8,/1.1,L,19,0.6,0.8,/;pep_alphas.csv'; do \
	  rm -rf $$d && mkdir -p $$d/out && cp tables/*.csv $$d/; \
	  sed -i "$${edit%;*}" $$d/$${edit#*;}; \
	  if cmp -s $$d/$${edit#*;} tables/$${edit#*;}; then echo "check-tables: edit '$$edit' did not apply"; exit 1; fi; \
	  if $(GEN_TABLES) $$d $$d/out 2>/dev/null; then echo "check-tables: generator accepted '$$edit'"; exit 1; fi; \
	done; echo "check-tables: the generator rejects 7 kinds of broken table"

TEST_TARGETS += check-tables

# pepfap fap as a user sees it: exit codes, the .fap shape, one value checked by hand
# (joy: PEP 3.2 = 0.74 -> Q14 12124; F12 = 12124 * 480 / 16384 = 355.2 -> 355): tests/cli/fap.sh.
.PHONY: check-cli-fap
check-cli-fap: $(TOOL)
	@sh tests/cli/fap.sh $(TOOL) $(BUILD)

TEST_TARGETS += check-cli-fap
