# SPDX-License-Identifier: Zlib
# pepfap speak (issue 15 item 2): tools/pepfap/cmd_speak.c + speech.c; espeak-ng at run time.
#
#   make test-speak    "papa mama" against espeak-ng's own phoneme times, the .wav against
#                      espeak-ng -w, output kinds, exit codes, a missing espeak-ng
$(BUILD)/speak/es_phonemes: tests/speak/es_phonemes.c
	@mkdir -p $(dir $@)
	$(CC) -std=c99 -D_POSIX_C_SOURCE=200809L $(WARN) -o $@ $<

.PHONY: test-speak
test-speak: $(TOOL) $(SERIAL_DEMO) $(BUILD)/speak/es_phonemes
	@sh tests/speak/run.sh $(BUILD)
TEST_TARGETS += test-speak
