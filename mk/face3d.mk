# SPDX-License-Identifier: Zlib
# The 3-D head (issue 12 items 2-3): face3d/ holds the mesh + FAP deformation (face3d.c), the
# software renderer + PNG encoder (raster.c), the WebAssembly glue (wasm.c) and the WebGL2 module
# (face3d.js). No libc in the C: the same files build natively (tests, pepfap render --3d) and
# freestanding for wasm32.
#
#   build/face3d/face3d.wasm     face.c + face3d.c, wasm32, for face3d.js (pages embed it as base64)
#   make faces3d                 build/faces3d.png: the eight Table 4 expressions, 3/4 view (look at it)
#   make docs-faces3d            docs/faces3d.png (the README's picture): it, recompressed by
#                                face3d/png_pack.py (the encoder itself writes stored blocks)
#   make test-face3d             (part of make test) the deformation tests natively and under
#                                ASan+UBSan, the wasm builds with no imports, render --3d end to end

FACE3D_DIR     := $(BUILD)/face3d
FACE3D_SRCS    := face3d/face3d.c face3d/raster.c
FACE3D_OBJS    := $(FACE3D_SRCS:%.c=$(BUILD)/obj/%.o)
FACE3D_CLANG   ?= $(TARGET_CC_wasm)
FACE3D_WASM    := $(FACE3D_DIR)/face3d.wasm
FACE3D_JS      := face3d/face3d.js
FACE3D_FAP     := $(SHARED)/data/fap/crystal-ttvs/7_basic_emotion.fap
FACE3D_WASM_CFLAGS := $(TARGET_ARCH_wasm) -std=c99 -O2 -ffreestanding -nostdlib -Iinclude -Ihost -Itools/pepfap -Iface3d \
    $(WARN)
FACE3D_WASM_LDFLAGS := $(TARGET_ARCH_wasm) -nostdlib -fuse-ld=lld -Wl,--no-entry -Wl,--strip-debug \
    -Wl,-z,stack-size=262144 -Wl,--export-dynamic

# The tool and the tests link the face3d objects like the tool's own.
TOOL_OBJS += $(FACE3D_OBJS)

$(BUILD)/obj/face3d/%.o: face3d/%.c $(wildcard face3d/*.h) $(wildcard host/face.h) $(wildcard include/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -Iface3d -c $< -o $@

$(BUILD)/obj/tools/pepfap/cmd_render.o: $(wildcard face3d/*.h)
$(BUILD)/obj/tools/pepfap/cmd_render.o: HOST_CFLAGS += -Iface3d
$(BUILD)/tests/test_face3d: HOST_CFLAGS += -Iface3d
$(BUILD)/tests/test_face3d: $(wildcard face3d/*.h)

# As for the editor's module: a failing wasm build leaves an empty module (the pages then show
# the 2-D face only) and does not break `make all`; make test-face3d fails on it.
$(FACE3D_WASM): host/face.c face3d/face3d.c face3d/wasm.c $(wildcard face3d/*.h) host/face.h mk/face3d.mk
	@mkdir -p $(FACE3D_DIR)
	@if $(FACE3D_CLANG) $(FACE3D_WASM_CFLAGS) -c host/face.c -o $(FACE3D_DIR)/face.o 2>$(FACE3D_DIR)/wasm.log && \
	    $(FACE3D_CLANG) $(FACE3D_WASM_CFLAGS) -c face3d/face3d.c -o $(FACE3D_DIR)/face3d.o 2>>$(FACE3D_DIR)/wasm.log && \
	    $(FACE3D_CLANG) $(FACE3D_WASM_CFLAGS) -c face3d/wasm.c -o $(FACE3D_DIR)/wasm.o 2>>$(FACE3D_DIR)/wasm.log && \
	    $(FACE3D_CLANG) $(FACE3D_WASM_LDFLAGS) -o $@ $(FACE3D_DIR)/face.o $(FACE3D_DIR)/face3d.o $(FACE3D_DIR)/wasm.o 2>>$(FACE3D_DIR)/wasm.log; then \
	    echo "face3d: built $@ ($$(wc -c < $@) bytes)"; \
	else \
	    cat $(FACE3D_DIR)/wasm.log >&2; \
	    echo "face3d: WARNING: the WebAssembly build failed (see $(FACE3D_DIR)/wasm.log); pages show no 3-D head" >&2; \
	    : > $@; \
	fi

.PHONY: face3d-wasm faces3d docs-faces3d test-face3d
face3d-wasm: $(FACE3D_WASM)

$(BUILD)/faces3d.png: $(TOOL)
	$(TOOL) render --3d --sheet -o $@

faces3d: $(BUILD)/faces3d.png
	@echo "faces3d: $(BUILD)/faces3d.png (Table 4 expressions, 3-D, 3/4 view): open and look"

docs-faces3d: $(BUILD)/faces3d.png
	python3 face3d/png_pack.py $(BUILD)/faces3d.png docs/faces3d.png

# wasm: built from the files alone (no imports), runs under node with the spec's displacements;
# render --3d: usage errors, one frame, a sheet, decoded by Python's zlib with every CRC checked.
test-face3d: $(TOOL) $(FACE3D_WASM) $(BUILD)/tests/test_face3d
	@set -e; d=$(FACE3D_DIR)/test; mkdir -p $$d; t=$(TOOL); \
	./$(BUILD)/tests/test_face3d >/dev/null 2>&1 || { ./$(BUILD)/tests/test_face3d; exit 1; }; \
	echo "test-face3d: deformation unit tests passed (tests/test_face3d.c)"; \
	[ -s $(FACE3D_WASM) ] || { echo "test-face3d: the wasm is empty"; exit 1; }; \
	if command -v $(TARGET_NM_wasm) >/dev/null 2>&1; then \
	  undef=$$($(TARGET_NM_wasm) -u $(FACE3D_DIR)/face.o $(FACE3D_DIR)/face3d.o $(FACE3D_DIR)/wasm.o | grep -v -e __stack_pointer -e ':$$' -e '^$$' \
	           | awk '{print $$2}' | grep -v -x -e face_fapu -e face_points -e face3d_build -e face3d_deform || true); \
	  [ -z "$$undef" ] || { echo "test-face3d: the wasm objects need: $$undef"; exit 1; }; \
	  echo "test-face3d: the wasm needs nothing from outside (no libc, no imports)"; fi; \
	if command -v node >/dev/null 2>&1; then node tests/face3d/wasm_check.js $(FACE3D_WASM); \
	else echo "test-face3d: node not installed: the wasm was not run (make test-editor runs it in Chromium)"; fi; \
	for bad in "--3d --html" "--3d --yaw x" "--3d --zoom 0" "--3d --pitch 500"; do \
	  st=0; $$t render $$bad -o $$d/bad.png 2>$$d/err.txt || st=$$?; \
	  [ "$$st" = 2 ] || { echo "test-face3d: 'render $$bad' exit $$st, expected 2"; exit 1; }; \
	  grep -q '^pepfap render: ' $$d/err.txt || { echo "test-face3d: '$$bad': no 'pepfap render:' message"; exit 1; }; \
	done; \
	$$t render --3d -o $$d/neutral.png; $$t render --3d --preset joy -o - > $$d/joy.png; \
	$$t render --3d --preset joy --label joy --yaw -40 --pitch -10 --zoom 1.3 -o $$d/joy-turned.png; \
	$$t render --3d --sheet -o $$d/sheet.png; \
	python3 tests/face3d/png_check.py $$d/neutral.png 300 330 >/dev/null; \
	python3 tests/face3d/png_check.py $$d/joy-turned.png 300 354 >/dev/null; \
	python3 tests/face3d/png_check.py $$d/sheet.png 1200 742 >/dev/null || { echo "test-face3d: the sheet is not 4 x 2 faces"; exit 1; }; \
	python3 tests/face3d/png_check.py --differ $$d/neutral.png $$d/joy.png || { echo "test-face3d: joy looks neutral"; exit 1; }; \
	$$t render --3d --preset joy -o $$d/joy2.png; cmp -s $$d/joy.png $$d/joy2.png || { echo "test-face3d: render --3d is not deterministic"; exit 1; }; \
	$$t render --3d $(FACE3D_FAP) --frame 4 -o $$d/frame4.png; python3 tests/face3d/png_check.py $$d/frame4.png 300 330 >/dev/null; \
	python3 face3d/png_pack.py $$d/sheet.png $$d/sheet-packed.png; python3 tests/face3d/png_check.py --same $$d/sheet.png $$d/sheet-packed.png || \
	  { echo "test-face3d: png_pack.py changed the pixels"; exit 1; }; \
	if [ -f docs/faces3d.png ]; then python3 tests/face3d/png_check.py --same $$d/sheet.png docs/faces3d.png || \
	  echo "test-face3d: warning: docs/faces3d.png is not what the head draws now: make docs-faces3d"; fi; \
	echo "test-face3d: render --3d checks passed (PNGs decoded with zlib, CRCs checked)"

TEST_TARGETS += test-face3d
CLEAN_FILES  +=

# Timing of the 3-D head (not part of make test or BENCHMARKS.md): host build/deform/raster, and
# the wasm's f3_update under node.
.PHONY: bench-face3d
$(FACE3D_DIR)/face3d_time: bench/face3d_time.c $(FACE3D_OBJS) $(BUILD)/obj/host/face.o $(LIB) $(wildcard face3d/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -Iface3d -o $@ $< $(FACE3D_OBJS) $(BUILD)/obj/host/face.o $(LIB) -lm
bench-face3d: $(FACE3D_DIR)/face3d_time $(FACE3D_WASM)
	@$(FACE3D_DIR)/face3d_time
	@if command -v node >/dev/null 2>&1; then node bench/face3d_wasm_time.js $(FACE3D_WASM); fi
