# SPDX-License-Identifier: Zlib
# Core (issue 2): table generation and its CI check.
#
# tables/*.csv --(tables/gen_tables.c, a host C program)--> src/pepfap_tables.c + src/pepfap_tables.h
#                                                            + include/pepfap_expr_names.h (public)
# The generated files are committed. `make` regenerates them when a CSV or the generator changes
# (the generator rewrites a file only if its content changed); `check-tables` (part of make test)
# regenerates into build/ and fails if that differs from what is committed in src/.

GEN_CC      ?= cc
GEN_TABLES  := $(BUILD)/gen/gen_tables
TABLE_CSVS  := $(sort $(wildcard tables/*.csv))
TABLES_GEN  := src/pepfap_tables.c src/pepfap_tables.h include/pepfap_expr_names.h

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
	@for f in src/pepfap_tables.c src/pepfap_tables.h include/pepfap_expr_names.h; do \
	  cmp -s $(BUILD)/check-tables/$${f#*/} $$f || { \
	    echo "check-tables: $$f differs from what tables/*.csv generate; run make and commit it"; \
	    diff -u $$f $(BUILD)/check-tables/$${f#*/} | head -20; exit 1; }; done
	@# CI runs `make all` first, which regenerates src/ from the CSV files: the check above then
	@# compares the generator with itself. So, when tables/ is as committed, the committed C
	@# must be what the committed CSV files generate (a CSV edit committed without its C fails).
	@if [ "$$(git rev-parse --show-toplevel 2>/dev/null)" = "$$(pwd -P)" ] && git cat-file -e HEAD:include/pepfap_expr_names.h 2>/dev/null; then \
	  if git diff --quiet HEAD -- tables/; then \
	    for f in src/pepfap_tables.c src/pepfap_tables.h include/pepfap_expr_names.h; do \
	      git show HEAD:$$f | cmp -s - $(BUILD)/check-tables/$${f#*/} || { \
	        echo "check-tables: the committed $$f is not what the committed tables/*.csv generate; run make and commit $$f"; \
	        exit 1; }; done; \
	    echo "check-tables: committed src/pepfap_tables.* and include/pepfap_expr_names.h match the committed tables/*.csv"; \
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
# (joy: PEP 3.2 = 0.74 -> Q14 12124; F12 = 12124 * 480 / 16384 = 355.2 -> 355).
.PHONY: check-cli-fap
check-cli-fap: $(TOOL)
	@set -e; t=$(TOOL); \
	$$t fap --help >/dev/null; \
	for bad in "--preset nosuch" "--pep 1.1=1.5" "--pep 4.1L=0" "--blend joy" "--frobnicate"; do \
	  rc=0; $$t fap $$bad >/dev/null 2>&1 || rc=$$?; \
	  [ $$rc -eq 2 ] || { echo "check-cli-fap: '$$bad' exited $$rc, want 2"; exit 1; }; done; \
	$$t fap --preset joy > $(BUILD)/joy.fap; \
	[ "$$(head -1 $(BUILD)/joy.fap)" = "2.1 pepfap 25 1" ] || { echo "check-cli-fap: bad header"; exit 1; }; \
	[ "$$(wc -l < $(BUILD)/joy.fap)" -eq 3 ] || { echo "check-cli-fap: want 3 lines"; exit 1; }; \
	$$t fap --preset joy --table | grep -q '^F12  raise_l_cornerlip  *355  MNS' || { echo "check-cli-fap: joy F12 != 355"; exit 1; }; \
	rc=0; $$t fap --preset joy -o /nonexistent/dir/x.fap 2>$(BUILD)/fap-err.txt || rc=$$?; [ $$rc -eq 1 ] || { echo "check-cli-fap: unwritable -o exited $$rc"; exit 1; }; \
	if [ -w /dev/full ]; then rc=0; $$t fap --preset joy > /dev/full 2>/dev/null || rc=$$?; \
	  [ $$rc -eq 1 ] || { echo "check-cli-fap: a full stdout exited $$rc, want 1"; exit 1; }; fi; \
	grep -q '^pepfap fap: /nonexistent/dir/x.fap: cannot write: ' $(BUILD)/fap-err.txt || { echo "check-cli-fap: unwritable -o: message does not name the file"; exit 1; }; \
	for bad in "--pep 1.1=nan" "--pep 1.1=inf" "--pep 1.1=0.5junk" "--pep 1.1=1e309" "--pep 1.1=0x0.8" "--pep 9.9=1" "--preset joy@2" "--preset joy@" "--blend joy:anger:2" "--pep"; do \
	  rc=0; $$t fap $$bad >/dev/null 2>$(BUILD)/fap-err.txt || rc=$$?; \
	  [ $$rc -eq 2 ] || { echo "check-cli-fap: '$$bad' exited $$rc, want 2"; exit 1; }; \
	  [ $$(wc -l < $(BUILD)/fap-err.txt) -eq 1 ] && grep -q '^pepfap fap: --' $(BUILD)/fap-err.txt || \
	    { echo "check-cli-fap: '$$bad': want one line 'pepfap fap: --...'"; cat $(BUILD)/fap-err.txt; exit 1; }; done; \
	grep -qx 'pepfap fap: --pep needs a value' $(BUILD)/fap-err.txt || { echo "check-cli-fap: bad message for a missing --pep value"; exit 1; }; \
	echo "check-cli-fap: ok"

TEST_TARGETS += check-cli-fap
