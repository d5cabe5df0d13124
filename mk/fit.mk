# SPDX-License-Identifier: Zlib
# Fitting (issue 17): pepfap fit, PEP tracks, calibration of the open coefficients, the fidelity
# report.
#
# The host tool plays PEP tracks (and any serial-demo script) with the demo's own script player,
# so the tool links examples/serial_demo/script.c.
HOST_CFLAGS += -Iexamples/serial_demo
SCRIPT_OBJ  := $(BUILD)/obj/examples/serial_demo/script.o
TOOL_OBJS   += $(SCRIPT_OBJ)

$(SCRIPT_OBJ): examples/serial_demo/script.c examples/serial_demo/script.h $(wildcard include/*.h) src/pepfap_tables.h
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -c $< -o $@

.PHONY: test-fit
test-fit: $(TOOL) $(BUILD)/serial_demo
	@bash tests/fit/run.sh $(BUILD) $(SHARED)
TEST_TARGETS += test-fit

# The fidelity report (docs/fidelity.md): the presets against the authors' lab targets, with the
# hand-set tables (compiled in) and with tables/calibrated (pepfap calibrate's output, checked to
# be a table set the generator takes). `make calibrate` refits tables/calibrated.
FIDELITY_REF := $(SHARED)/data/fap/crystal-ttvs/7_basic_emotion.fap
FID_DIR      := $(BUILD)/fidelity
.PHONY: fidelity calibrate check-calibrated
# (c) of the bound: the coefficients held (the tables compiled in) and Table 4's rows re-fitted
# to the lab instead, by pepfap fit: what the presets would need to be.
FIT_PRESETS := tables/calibrated/presets_fitted.pep
calibrate: $(TOOL)
	@mkdir -p tables/calibrated
	$(TOOL) calibrate $(FIDELITY_REF) -o tables/calibrated
	$(TOOL) fit $(FIDELITY_REF) -o $(FIT_PRESETS) --quiet > /dev/null

check-calibrated: $(GEN_TABLES)
	@rm -rf $(FID_DIR) && mkdir -p $(FID_DIR)/tables $(FID_DIR)/src
	cp tables/*.csv $(FID_DIR)/tables/ && cp tables/calibrated/*.csv $(FID_DIR)/tables/
	$(GEN_TABLES) $(FID_DIR)/tables $(FID_DIR)/src > /dev/null
	@echo "check-calibrated: tables/calibrated is a table set the generator takes"

# The bound (tables/README.md, "The fidelity bound"): per preset, the best r and sign agreement any
# coefficient set can reach under each constraint set, computed by the tool (C) and again by
# tests/fit/bound.py (Python, the model written out from the paper, exact inner solves); they
# must agree, each bound must be reached by its own face and no table set may exceed it.
.PHONY: check-bound
check-bound: $(TOOL)
	@bash tests/fit/bound.sh $(BUILD) $(FIDELITY_REF)
TEST_TARGETS += check-bound

fidelity: $(TOOL) check-calibrated
	@{ echo "# Fidelity: the presets against the paper authors' lab targets"; echo; \
	   echo "\`make fidelity\` writes this page. Reference: \`ref/data/fap/crystal-ttvs/7_basic_emotion.fap\`"; \
	   echo "(the lab's FAP targets, ref/spec/fap-files-and-data.md B.1). Each preset is the paper's Table 4 row"; \
	   echo "through pep_to_fap() with the default options. r: Pearson over the 40 PEP-driven FAPs (an FAP the"; \
	   echo "reference does not flag counts as 0), then over the 36 the lab records (it has no eyeball FAPs);"; \
	   echo "signs: the FAPs both move by 5 units or more. Why the calibrated set is not the default:"; \
	   echo "tables/README.md, \"Calibration against the lab targets\"."; echo; \
	   echo "## The tables compiled in (tables/*.csv)"; echo; \
	   $(TOOL) fidelity $(FIDELITY_REF) | tail -n +3; echo; \
	   echo "## Calibrated (tables/calibrated/, \`pepfap calibrate\`)"; echo; \
	   $(TOOL) fidelity $(FIDELITY_REF) --tables $(FID_DIR)/tables | tail -n +3; echo; \
	   echo "## The bound: the best each preset could reach (tables/README.md, \"The fidelity bound\")"; echo; \
	   echo "Per preset, over every coefficient set a constraint set allows, that preset alone (coefficients"; \
	   echo "shared between presets can only do worse: an upper bound on any calibration). A0: the tables'"; \
	   echo "constraints (Table 1 signs, Table 2, 1.3's 0.9008/0.7584, Table 4, the coupling signs of paper 8.6);"; \
	   echo "A: the issue's (coupling signs free: eq. 4 gives magnitudes only); A13: A without 0.9008/0.7584;"; \
	   echo "B: A with Table 1's signs free; C: B with Table 4's rows fitted. r now: the tables compiled in."; \
	   echo "Sign bound: the most that can agree with every PEP the row sets still moving its key FAP."; echo; \
	   $(TOOL) fidelity $(FIDELITY_REF) --bound | tail -n +3; echo; \
	   echo "## (c) Table 4 re-fitted, the tables compiled in (\`$(FIT_PRESETS)\`)"; echo; \
	   echo "The coefficients as compiled in, each preset's PEPs fitted to its lab record by \`pepfap fit\`"; \
	   echo "(weighted least squares, couplings on) and played by \`pepfap fap --track\`: what the presets"; \
	   echo "would need to be for the lab's faces. Not Table 4 as printed."; echo; \
	   $(TOOL) fap --track $(FIT_PRESETS) -o $(FID_DIR)/fitted.fap && \
	   $(TOOL) fidelity $(FIDELITY_REF) --faces $(FID_DIR)/fitted.fap | tail -n +3; echo; \
	   echo "## (d) The joint search under the issue's constraints (\`tests/fit/jointfit.py\`, \`make joint-fit\`)"; echo; \
	   echo "Table 4 as printed, Table 1's key signs, Table 2, 0.9008/0.7584, |alpha| <= 1, coupling strengths"; \
	   echo "in [0, 1] of either sign, extremes within the coding range: the best coefficient set found for all"; \
	   echo "six presets at once (\`tests/fit/joint/all6.json\`), through the tool's model at the lab's scale:"; echo; \
	   $(PYN) tests/fit/jointfit.py $(FIDELITY_REF) --check tests/fit/joint/all6.json --tables $(FID_DIR)/joint > /dev/null && \
	   $(TOOL) fidelity $(FIDELITY_REF) --tables $(FID_DIR)/joint | tail -n +3; echo; \
	   echo "The same search with every preset's face within a factor 2 of the lab's size (least-squares gain;"; \
	   echo "\`--size 2\`, \`tests/fit/joint/all6_size2.json\`), extremes rounded to whole units:"; \
	   echo "\`tables/calibrated/joint/\` (make check-bound: the generator takes it, and the library's fixed-point"; \
	   echo "pep_to_fap() built with it gives these figures too):"; echo; \
	   $(TOOL) fidelity $(FIDELITY_REF) --tables tables/calibrated/joint | tail -n +3; echo; \
	   echo "The partition value (tables/README.md, \"The fidelity bound\", item 5): the best found for each group"; \
	   echo "alone, the groups' coefficients decoupled (a relaxation of the joint problem):"; echo; \
	   for g in joy_surprise anger_disgust_fear_sadness; do \
	     $(PYN) tests/fit/jointfit.py $(FIDELITY_REF) --check tests/fit/joint/$$g.json | \
	       awk -v g=$$g '$$1 == "objective" { printf "- %s: sum of r %s (mean %s)\n", g, $$4, $$2 }'; done; \
	   $(PYN) -c 'import json, sys; s = sum(json.load(open(f))["objective"] * len(json.load(open(f))["presets"]) for f in sys.argv[1:]); print("- together: %.4f, **mean r %.4f at most if these are the groups\x27 optima** (0.85 needs 5.1)" % (s, s / 6))' \
	     tests/fit/joint/joy_surprise.json tests/fit/joint/anger_disgust_fear_sadness.json; \
	   $(PYN) -c 'import json, sys; w = [json.load(open(f)) for f in sys.argv[1:]]; s = sum(x["objective"] * len(x["presets"]) for x in w); print("- three and three (tests/fit/joint/triples/, 90 s each): " + ", ".join("%s %.4f" % ("+".join(x["presets"]), x["objective"] * 3) for x in w) + ": together %.4f, mean r %.4f" % (s, s / 6))' \
	     tests/fit/joint/triples/anger_fear_sadness.json tests/fit/joint/triples/disgust_joy_surprise.json; \
	   $(PYN) tests/fit/jointfit.py $(FIDELITY_REF) --relaxed | awk '/^joy\+surprise|^proven/ { print "- " $$0 }'; \
	   echo "- the branch and bound (tests/fit/bnb.py, tables/README.md item 5; the certificate tests/fit/joint/proof.json.gz):"; \
	   $(PYN) tests/fit/bnb.py $(FIDELITY_REF) --check tests/fit/joint/proof.json.gz | sed 's/^/  - /'; \
	   echo "  - what that covers: the real-valued model (every coefficient set under the issue's constraints,"; \
	   echo "    Table 4 as printed); through pep_to_fap()'s rounding and saturation: tables/README.md item 5"; echo; \
	   echo "Every pair of presets alone (\`tests/fit/joint/pairs/\`, 40 s of search each): what one coefficient set"; \
	   echo "for the two can reach; compare the per-preset bounds (A) above."; echo; \
	   $(PYN) tests/fit/jointfit.py $(FIDELITY_REF) --pair-table tests/fit/joint/pairs/*.json tests/fit/joint/joy_surprise.json; } > docs/fidelity.md.tmp
	@mv docs/fidelity.md.tmp docs/fidelity.md
	@echo "fidelity: docs/fidelity.md"
TEST_TARGETS += check-calibrated

# The joint search (tests/fit/jointfit.py, needs python3-numpy and python3-scipy): basin hopping
# over every open coefficient under the issue's constraints, for all six presets and for the two
# groups of the partition value; rewrites the witnesses in tests/fit/joint/ when it finds better
# (about 15 minutes of one core; not part of make test, which checks the witnesses).
PYN := $(firstword $(foreach p,python3 /usr/bin/python3,$(shell $(p) -c 'import numpy, scipy' 2>/dev/null && echo $(p))))
JOINT_SECONDS ?= 300
.PHONY: joint-fit
joint-fit:
	@test -n "$(PYN)" || { echo "joint-fit: no python3 with numpy and scipy (scripts/setup-debian.sh)"; exit 1; }
	@mkdir -p $(BUILD)/joint
	@for g in anger,disgust,fear,sadness,surprise,joy:all6 joy,surprise:joy_surprise anger,disgust,fear,sadness:anger_disgust_fear_sadness; do \
	  p=$${g%%:*}; n=$${g##*:}; \
	  $(PYN) tests/fit/jointfit.py $(FIDELITY_REF) --presets $$p --seconds $(JOINT_SECONDS) --seed 1 \
	    --start tests/fit/joint/$$n.json -o $(BUILD)/joint/$$n.json || exit 1; \
	  $(PYN) -c 'import json, sys; a, b = (json.load(open(f))["objective"] for f in sys.argv[1:]); sys.exit(0 if a > b + 1e-6 else 1)' \
	    $(BUILD)/joint/$$n.json tests/fit/joint/$$n.json && cp $(BUILD)/joint/$$n.json tests/fit/joint/$$n.json && echo "joint-fit: $$n improved"; \
	done; true

# The proof (tests/fit/bnb.py, tables/README.md "The fidelity bound" item 5): the branch and bound
# that writes a certificate like tests/fit/joint/proof.json.gz (make check-bound checks the
# committed one). BNB_SECONDS of search per coupling sign of the four (the committed certificate
# took some 50 minutes of one core in stages, refined with --resume); not part of make test.
BNB_SECONDS ?= 1200
.PHONY: joint-proof
joint-proof:
	@test -n "$(PYN)" || { echo "joint-proof: no python3 with numpy and scipy (scripts/setup-debian.sh)"; exit 1; }
	@mkdir -p $(BUILD)/joint
	$(PYN) tests/fit/bnb.py $(FIDELITY_REF) --search js --target 1.7545 --seconds 120 -o $(BUILD)/joint/js.json.gz
	$(PYN) tests/fit/bnb.py $(FIDELITY_REF) --search four --target 3.33 --seconds $(BNB_SECONDS) -o $(BUILD)/joint/four.json.gz
	$(PYN) tests/fit/bnb.py $(FIDELITY_REF) --merge $(BUILD)/joint/js.json.gz $(BUILD)/joint/four.json.gz -o $(BUILD)/joint/proof.json.gz
	$(PYN) tests/fit/bnb.py $(FIDELITY_REF) --check $(BUILD)/joint/proof.json.gz
