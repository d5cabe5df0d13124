# SPDX-License-Identifier: Zlib
# The expression editor page (issue 7): the library and the face renderer compiled to
# WebAssembly, embedded with the page's HTML/CSS/JS into one self-contained HTML file, which is
# compiled into the host tool (`pepfap editor -o editor.html` writes it).
#
#   build/editor/pepfap.wasm      library + host/face.c + editor/wasm_glue.c, wasm32
#   build/editor/editor.html      the page (template + CSS + JS + wasm as base64)
#   build/editor/editor_page.h    the page as a C array, included by tools/pepfap/cmd_editor.c
#   make test-editor              headless Chromium test; leaves build/editor.png (and
#                                 build/editor-face.png, the face close up) to look at
#
# A failing wasm build does not break `make all` for everyone: it leaves an empty module, the
# page then says so, and `make test-editor` fails loudly.

EDITOR_DIR    := $(BUILD)/editor
EDITOR_CLANG  ?= $(TARGET_CC_wasm)
EDITOR_FACE   := $(wildcard host/face.c)
# The library sources (its generated tables are committed in src/), the face, the glue.
EDITOR_WASM_SRCS = $(LIB_SRCS) $(EDITOR_FACE) editor/wasm_glue.c
EDITOR_WASM_CFLAGS := $(TARGET_ARCH_wasm) -std=c99 -O2 -ffreestanding -nostdlib \
    -isystem editor/wasm_include -Iinclude -Ihost -Itools/pepfap $(if $(EDITOR_FACE),-DEDITOR_HAVE_FACE) \
    -Wall -Wextra -Wno-unused-parameter
# The glue is ours: held to the house warnings (others' files get -Wall -Wextra, not -Werror).
EDITOR_GLUE_STRICT := -Wpedantic -Wconversion -Wshadow -Wstrict-prototypes -Werror
EDITOR_WASM_LDFLAGS := $(TARGET_ARCH_wasm) -nostdlib -fuse-ld=lld -Wl,--no-entry -Wl,--strip-debug \
    -Wl,-z,stack-size=1048576
EDITOR_PARTS  := editor/page.html editor/editor.css editor/editor.js

# Each source is compiled on its own; one that does not compile for wasm (say, a codec file in
# the middle of a change) is skipped with a note, and only matters if the editor needs it: the
# link then fails on its missing symbols.
$(EDITOR_DIR)/pepfap.wasm: $(EDITOR_WASM_SRCS) $(wildcard include/*.h) $(wildcard src/*.h) \
        $(wildcard host/face.h) $(wildcard editor/wasm_include/*.h) mk/editor.mk
	@rm -rf $(EDITOR_DIR)/wasm-obj && mkdir -p $(EDITOR_DIR)/wasm-obj
	@: > $(EDITOR_DIR)/wasm.log; objs=; \
	for f in $(EDITOR_WASM_SRCS); do \
	    o=$(EDITOR_DIR)/wasm-obj/$$(echo $$f | tr / _).o; \
	    strict=; [ $$f != editor/wasm_glue.c ] || strict="$(EDITOR_GLUE_STRICT)"; \
	    if $(EDITOR_CLANG) $(EDITOR_WASM_CFLAGS) $$strict -c $$f -o $$o 2>>$(EDITOR_DIR)/wasm.log; then objs="$$objs $$o"; \
	    else echo "editor: note: $$f does not compile for wasm32 (skipped; see $(EDITOR_DIR)/wasm.log)" >&2; fi; \
	done; \
	if $(EDITOR_CLANG) $(EDITOR_WASM_LDFLAGS) -o $@ $$objs 2>>$(EDITOR_DIR)/wasm.log; then \
	    echo "editor: built $@ ($$(wc -c < $@) bytes)"; \
	else \
	    cat $(EDITOR_DIR)/wasm.log >&2; \
	    echo "editor: WARNING: the WebAssembly link failed (see $(EDITOR_DIR)/wasm.log); the editor page will not work" >&2; \
	    : > $@; \
	fi

# The page generator the editor and the live view share (tools/gen_page.c), and an empty part.
GEN_PAGE := $(BUILD)/gen/gen_page
$(GEN_PAGE): tools/gen_page.c
	@mkdir -p $(dir $@)
	$(CC) -std=c99 -D_POSIX_C_SOURCE=200809L $(WARN) -O2 -o $@ $<
$(BUILD)/gen/empty:
	@mkdir -p $(dir $@)
	@: > $@

# The page and the C array, in one step; with the 3-D face (mk/face3d.mk) when it is there.
EDITOR_FACE3D := $(if $(wildcard face3d/face3d.js),face3d/face3d.js $(BUILD)/face3d/face3d.wasm,$(BUILD)/gen/empty $(BUILD)/gen/empty)
$(EDITOR_DIR)/editor.html $(EDITOR_DIR)/editor_page.h &: $(GEN_PAGE) $(EDITOR_PARTS) $(EDITOR_DIR)/pepfap.wasm $(EDITOR_FACE3D)
	@mkdir -p $(dir $@)
	$(GEN_PAGE) editor_page editor/page.html $(EDITOR_DIR)/editor.html $(EDITOR_DIR)/editor_page.h \
	    CSS=editor/editor.css JS=editor/editor.js WASM_BASE64=base64:$(EDITOR_DIR)/pepfap.wasm \
	    FACE3D_JS=$(word 1,$(EDITOR_FACE3D)) FACE3D_WASM_BASE64=base64:$(word 2,$(EDITOR_FACE3D))

$(BUILD)/obj/tools/pepfap/cmd_editor.o: $(EDITOR_DIR)/editor_page.h
$(BUILD)/obj/tools/pepfap/cmd_editor.o: HOST_CFLAGS += -I$(EDITOR_DIR)

# The serial demo's own script parser, to check the editor's script lines (tests/editor).
$(EDITOR_DIR)/script_check: tests/editor/script_check.c examples/serial_demo/script.c \
        examples/serial_demo/script.h $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -Iexamples/serial_demo -o $@ tests/editor/script_check.c \
	    examples/serial_demo/script.c $(LIB)

.PHONY: test-editor
test-editor: $(TOOL) $(EDITOR_DIR)/script_check
	@tests/editor/run.sh $(TOOL) $(BUILD) $(EDITOR_DIR)/script_check

TEST_TARGETS += test-editor
