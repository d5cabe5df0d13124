# SPDX-License-Identifier: Zlib
# The live view (issue 12 item 1): `pepfap view` and `pepfap listen --view` serve one page that
# shows the stream as it arrives (tools/pepfap/cmd_view.c, tools/pepfap/httpd.c).
#
#   build/view/view.html      the page: view/page.html + view.css + view.js, the editor's wasm
#                             (2-D face, build/editor/pepfap.wasm) and, when face3d/ is there, the
#                             3-D head (face3d/face3d.js + build/face3d/face3d.wasm), all inline
#   build/view/view_page.h    the same bytes as a C array for cmd_view.c
#   make test-view            server tests + the demo stream over a pty -> pepfap view -> headless
#                             Chromium (tests/view); leaves build/view.png to look at
#   make bench-view           latency serial byte -> event on the socket, page draw rate
#                             (bench/view_bench.py; build/bench/view.txt)

VIEW_DIR   := $(BUILD)/view
VIEW_PARTS := view/page.html view/view.css view/view.js
# The 3-D head, once face3d/ exists (mk/face3d.mk builds its wasm); else empty parts.
VIEW_FACE3D_JS   := $(wildcard face3d/face3d.js)
VIEW_FACE3D_WASM := $(if $(VIEW_FACE3D_JS),$(BUILD)/face3d/face3d.wasm,$(BUILD)/gen/empty)
VIEW_FACE3D_JS_IN := $(if $(VIEW_FACE3D_JS),$(VIEW_FACE3D_JS),$(BUILD)/gen/empty)

# The page generator is the editor's (GEN_PAGE, mk/editor.mk, read before this file: tools/gen_page.c).
$(VIEW_DIR)/view.html $(VIEW_DIR)/view_page.h &: $(GEN_PAGE) $(VIEW_PARTS) $(EDITOR_DIR)/pepfap.wasm \
        $(VIEW_FACE3D_JS_IN) $(VIEW_FACE3D_WASM)
	@mkdir -p $(dir $@)
	$(GEN_PAGE) view_page view/page.html $(VIEW_DIR)/view.html $(VIEW_DIR)/view_page.h \
	    CSS=view/view.css JS=view/view.js WASM_BASE64=base64:$(EDITOR_DIR)/pepfap.wasm \
	    FACE3D_JS=$(VIEW_FACE3D_JS_IN) FACE3D_WASM_BASE64=base64:$(VIEW_FACE3D_WASM)

$(BUILD)/obj/tools/pepfap/cmd_view.o: $(VIEW_DIR)/view_page.h
$(BUILD)/obj/tools/pepfap/cmd_view.o: HOST_CFLAGS += -I$(VIEW_DIR)

.PHONY: test-view bench-view
test-view: $(TOOL) $(SERIAL_DEMO) $(E2E)/ptylink $(E2E)/fapcheck
	@tests/view/run.sh $(BUILD)

TEST_TARGETS += test-view

# Figures on stdout and in build/bench/view.txt (not in BENCHMARKS.md's results: the lead folds
# them in). Uses a pty, loopback sockets and headless Chromium; about 1 minute.
bench-view: $(TOOL) $(SERIAL_DEMO)
	@mkdir -p $(BUILD)/bench
	@timeout 300 python3 bench/view_bench.py $(BUILD) $(BUILD)/bench/view.txt

BENCH_TARGETS += bench-view
