# SPDX-License-Identifier: Zlib
# The preview renderer (issue 5): pepfap render, the face model in host/face.c.
#
#   make sheet         build/faces.svg + build/faces.png: the eight Table 4 expressions, and
#                      build/peps.png: each PEP alone at +1 and -1 (look at them)
#   make docs-sheet    copies faces.svg/.png to docs/ (the README's picture; render-test warns
#                      when docs/faces.svg is stale)
#   make render-test   (part of make test) the CLI end to end: well-formed SVG (xmllint) for one
#                      frame, a preset, a .fap frame and both contact sheets; usage errors; an
#                      .fba stream (pepfap encode) drawn exactly as pepfap decode's .fap of it; the
#                      HTML animation of a real .fap file played in headless Chromium; face.c
#                      compiled for wasm32 freestanding with no imports (the editor embeds it)

RENDER_DIR   := $(BUILD)/render
RENDER_CHROMIUM ?= $(shell command -v chromium 2>/dev/null)

.PHONY: sheet render-test render-wasm-check

$(BUILD)/faces.svg: $(TOOL)
	$(TOOL) render --sheet --scale 1.5 -o $@

$(BUILD)/faces.png: $(BUILD)/faces.svg
	rsvg-convert $< -o $@

$(BUILD)/peps.svg: $(TOOL)
	$(TOOL) render --pep-sheet -o $@

$(BUILD)/peps.png: $(BUILD)/peps.svg
	rsvg-convert $< -o $@

sheet: $(BUILD)/faces.png $(BUILD)/peps.png
	@echo "sheet: $(BUILD)/faces.png (Table 4 expressions) and $(BUILD)/peps.png (each PEP at +-1): open and look"

# The README's picture: refresh it after a change to the tables or the face, then commit docs/.
.PHONY: docs-sheet
docs-sheet: $(BUILD)/faces.svg $(BUILD)/faces.png
	cp $(BUILD)/faces.svg $(BUILD)/faces.png docs/

# Fails if face.c needs anything from outside itself when built like the editor builds it.
render-wasm-check:
	@if command -v $(TARGET_CC_wasm) >/dev/null 2>&1 && command -v $(TARGET_NM_wasm) >/dev/null 2>&1; then \
	  mkdir -p $(RENDER_DIR); \
	  $(call target_cc,wasm) -std=c99 $(WARN) -O2 -ffreestanding -nostdlib -Iinclude -Ihost -Itools/pepfap \
	    -c host/face.c -o $(RENDER_DIR)/face.wasm.o || exit 1; \
	  undef=$$($(TARGET_NM_wasm) -u $(RENDER_DIR)/face.wasm.o | grep -v __stack_pointer || true); \
	  if [ -n "$$undef" ]; then echo "render-wasm-check: face.c imports: $$undef"; exit 1; fi; \
	  echo "render-wasm-check: face.c builds for wasm32 with no imports"; \
	else echo "render-wasm-check: clang/llvm-nm not installed, skipped"; fi

render-test: $(TOOL) render-wasm-check
	@RENDER_CHROMIUM="$(RENDER_CHROMIUM)" sh tests/cli/render.sh $(TOOL) $(BUILD)

TEST_TARGETS += render-test
CLEAN_FILES  +=
