# The 3-D head (issue 12 items 2-3): face3d/ holds the mesh + FAP deformation (face3d.c), the
# software renderer + PNG encoder (raster.c), the WebAssembly glue (wasm.c) and the WebGL2 module
# (face3d.js). No libc in the C: the same files build natively (tests, pepfap render --3d) and
# freestanding for wasm32.
#
#   build/face3d/face3d.wasm     face.c + face3d.c, wasm32, for face3d.js (pages embed it as base64)
#   make faces3d                 build/faces3d.png: the eight Table 4 expressions, 3/4 view (look at it)
#   make docs-faces3d            copies it to docs/faces3d.png (the README's picture)
#   make test-face3d             (part of make test) the deformation tests natively and under
#                                ASan+UBSan, the wasm builds with no imports, render --3d end to end

FACE3D_DIR     := $(BUILD)/face3d
FACE3D_SRCS    := face3d/face3d.c face3d/raster.c
FACE3D_OBJS    := $(FACE3D_SRCS:%.c=$(BUILD)/obj/%.o)
FACE3D_CLANG   ?= clang
FACE3D_WASM    := $(FACE3D_DIR)/face3d.wasm
FACE3D_JS      := face3d/face3d.js
FACE3D_WASM_CFLAGS := --target=wasm32 -std=c99 -O2 -ffreestanding -nostdlib -Iinclude -Itools/pepfap -Iface3d \
    $(WARN)
FACE3D_WASM_LDFLAGS := --target=wasm32 -nostdlib -fuse-ld=lld -Wl,--no-entry -Wl,--strip-debug \
    -Wl,-z,stack-size=262144 -Wl,--export-dynamic

# The tool and the tests link the face3d objects like the tool's own.
TOOL_OBJS += $(FACE3D_OBJS)

$(BUILD)/obj/face3d/%.o: face3d/%.c $(wildcard face3d/*.h) $(wildcard tools/pepfap/face.h) $(wildcard include/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -Iface3d -c $< -o $@

$(BUILD)/obj/tools/pepfap/cmd_render.o: $(wildcard face3d/*.h)
$(BUILD)/obj/tools/pepfap/cmd_render.o: HOST_CFLAGS += -Iface3d
$(BUILD)/tests/test_face3d: HOST_CFLAGS += -Iface3d
$(BUILD)/tests/test_face3d: $(wildcard face3d/*.h)

$(FACE3D_WASM): tools/pepfap/face.c face3d/face3d.c face3d/wasm.c $(wildcard face3d/*.h) tools/pepfap/face.h mk/face3d.mk
	@mkdir -p $(FACE3D_DIR)
	$(FACE3D_CLANG) $(FACE3D_WASM_CFLAGS) -c tools/pepfap/face.c -o $(FACE3D_DIR)/face.o
	$(FACE3D_CLANG) $(FACE3D_WASM_CFLAGS) -c face3d/face3d.c -o $(FACE3D_DIR)/face3d.o
	$(FACE3D_CLANG) $(FACE3D_WASM_CFLAGS) -c face3d/wasm.c -o $(FACE3D_DIR)/wasm.o
	$(FACE3D_CLANG) $(FACE3D_WASM_LDFLAGS) -o $@ $(FACE3D_DIR)/face.o $(FACE3D_DIR)/face3d.o $(FACE3D_DIR)/wasm.o
	@echo "face3d: built $@ ($$(wc -c < $@) bytes)"

.PHONY: face3d-wasm faces3d docs-faces3d test-face3d
face3d-wasm: $(FACE3D_WASM)

$(BUILD)/faces3d.png: $(TOOL)
	$(TOOL) render --3d --sheet -o $@

faces3d: $(BUILD)/faces3d.png
	@echo "faces3d: $(BUILD)/faces3d.png (Table 4 expressions, 3-D, 3/4 view): open and look"

docs-faces3d: $(BUILD)/faces3d.png
	cp $(BUILD)/faces3d.png docs/faces3d.png
