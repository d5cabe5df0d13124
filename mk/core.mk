# Core (issue 2): table generation and its CI check.
#
# tables/*.csv --(tables/gen_tables.c, a host C program)--> src/pepfap_tables.c + src/pepfap_tables.h
# The generated files are committed. `make` regenerates them when a CSV or the generator changes
# (the generator rewrites a file only if its content changed); `check-tables` (part of make test)
# regenerates into build/ and fails if that differs from what is committed in src/.

GEN_CC      ?= cc
GEN_TABLES  := $(BUILD)/gen/gen_tables
TABLE_CSVS  := $(sort $(wildcard tables/*.csv))
TABLES_GEN  := src/pepfap_tables.c src/pepfap_tables.h

$(GEN_TABLES): tables/gen_tables.c
	@mkdir -p $(dir $@)
	$(GEN_CC) -std=c99 $(WARN) -O1 -o $@ $<

$(TABLES_GEN) &: $(TABLE_CSVS) tables/gen_tables.c | $(GEN_TABLES)
	$(GEN_TABLES) tables src
	@touch $(TABLES_GEN)

.PHONY: check-tables tables
tables: $(TABLES_GEN)

check-tables: $(GEN_TABLES)
	@rm -rf $(BUILD)/check-tables && mkdir -p $(BUILD)/check-tables
	$(GEN_TABLES) tables $(BUILD)/check-tables
	@for f in pepfap_tables.c pepfap_tables.h; do \
	  cmp -s $(BUILD)/check-tables/$$f src/$$f || { \
	    echo "check-tables: src/$$f differs from what tables/*.csv generate; run make and commit it"; \
	    diff -u src/$$f $(BUILD)/check-tables/$$f | head -20; exit 1; }; done
	@echo "check-tables: generated tables match tables/*.csv"

TEST_TARGETS += check-tables
