# SPDX-License-Identifier: Zlib
# Packaging (issue 13): every way into a firmware or host project, each checked in make test.
#
#   make check            the quick checks: unit tests (plain), table check, pepfap.mk lists, SPDX
#   make install          headers, static library, host tool, pepfap.pc under $(DESTDIR)$(PREFIX)
#   make uninstall        removes exactly what install put there
#   make arduino          build/arduino/pepfap/ (Arduino library layout) and build/arduino/pepfap-V.zip
#   test-install          stages an install, pkgconf --validate, builds and runs a consumer with
#                         pkg-config --cflags --libs, then uninstalls and checks nothing is left
#   test-cmake            a consumer with add_subdirectory(): host (run) and arm-none-eabi (built)
#   test-arduino          both Arduino examples built for the Uno with arduino-builder
#   check-platformio      library.json: the fields PlatformIO's manifest needs, paths that exist,
#                         the version equal to pepfap.h; a PlatformIO-style build of srcDir for AVR
#   check-pepfap-mk       every src/*.c is in pepfap.mk; each feature list links on its own
#   check-spdx            every source file names its licence (SPDX-License-Identifier)

PREFIX  ?= /usr/local
DESTDIR ?=
PEPFAP_VERSION_STR := $(shell sed -n 's/^\#define PEPFAP_VERSION_STRING "\(.*\)"/\1/p' include/pepfap.h)
PKG_DIR := $(BUILD)/pkg
PUBLIC_HEADERS := $(sort $(wildcard include/*.h))

.PHONY: check install uninstall arduino test-install test-cmake test-arduino check-platformio \
        check-pepfap-mk check-spdx

check: unit-tests check-tables check-pepfap-mk check-spdx
	@echo "check: 4 passed, 0 failed"

$(PKG_DIR)/pepfap.pc: packaging/pepfap.pc.in include/pepfap.h
	@mkdir -p $(dir $@)
	sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@VERSION@|$(PEPFAP_VERSION_STR)|' $< > $@.tmp && mv $@.tmp $@
.PHONY: $(PKG_DIR)/pepfap.pc

install: $(LIB) $(TOOL) $(PKG_DIR)/pepfap.pc
	install -d $(DESTDIR)$(PREFIX)/include/pepfap $(DESTDIR)$(PREFIX)/lib/pkgconfig $(DESTDIR)$(PREFIX)/bin
	install -m 644 $(PUBLIC_HEADERS) $(DESTDIR)$(PREFIX)/include/pepfap/
	install -m 644 $(LIB) $(DESTDIR)$(PREFIX)/lib/libpepfap.a
	install -m 644 $(PKG_DIR)/pepfap.pc $(DESTDIR)$(PREFIX)/lib/pkgconfig/pepfap.pc
	install -m 755 $(TOOL) $(DESTDIR)$(PREFIX)/bin/pepfap

uninstall:
	rm -f $(addprefix $(DESTDIR)$(PREFIX)/include/pepfap/,$(notdir $(PUBLIC_HEADERS)))
	-rmdir $(DESTDIR)$(PREFIX)/include/pepfap 2>/dev/null
	rm -f $(DESTDIR)$(PREFIX)/lib/libpepfap.a $(DESTDIR)$(PREFIX)/lib/pkgconfig/pepfap.pc \
	      $(DESTDIR)$(PREFIX)/bin/pepfap

test-install: $(LIB) $(TOOL)
	@rm -rf $(PKG_DIR)/stage && mkdir -p $(PKG_DIR)/stage
	$(MAKE) --no-print-directory install DESTDIR=$(abspath $(PKG_DIR)/stage) PREFIX=/opt/pepfap
	pkgconf --validate $(PKG_DIR)/stage/opt/pepfap/lib/pkgconfig/pepfap.pc
	set -e; export PKG_CONFIG_PATH=$(abspath $(PKG_DIR)/stage)/opt/pepfap/lib/pkgconfig \
	  PKG_CONFIG_SYSROOT_DIR=$(abspath $(PKG_DIR)/stage); \
	  test "$$(pkgconf --modversion pepfap)" = "$(PEPFAP_VERSION_STR)"; \
	  $(CC) -std=c99 -Wall -Wextra -Werror tests/consumer/consumer.c $$(pkgconf --cflags --libs pepfap) \
	    -o $(PKG_DIR)/consumer
	$(PKG_DIR)/consumer
	$(PKG_DIR)/stage/opt/pepfap/bin/pepfap --version | grep -qx 'pepfap $(PEPFAP_VERSION_STR) (stream format [0-9]*)'
	$(MAKE) --no-print-directory uninstall DESTDIR=$(abspath $(PKG_DIR)/stage) PREFIX=/opt/pepfap
	@left=$$(find $(PKG_DIR)/stage -type f); if [ -n "$$left" ]; then echo "uninstall left: $$left"; exit 1; fi
	@echo "test-install: install, pkgconf --validate, consumer, uninstall: ok"

test-cmake:
	@rm -rf $(PKG_DIR)/cmake-host $(PKG_DIR)/cmake-arm
	cmake -S tests/consumer -B $(PKG_DIR)/cmake-host -DPEPFAP_DIR=$(CURDIR) >$(PKG_DIR)/cmake-host.log
	cmake --build $(PKG_DIR)/cmake-host >>$(PKG_DIR)/cmake-host.log
	$(PKG_DIR)/cmake-host/consumer
	cmake -S tests/consumer -B $(PKG_DIR)/cmake-arm -DPEPFAP_DIR=$(CURDIR) \
	  -DCMAKE_TOOLCHAIN_FILE=$(CURDIR)/tests/consumer/arm-none-eabi.cmake >$(PKG_DIR)/cmake-arm.log
	cmake --build $(PKG_DIR)/cmake-arm >>$(PKG_DIR)/cmake-arm.log
	arm-none-eabi-readelf -h $(PKG_DIR)/cmake-arm/consumer | grep -q 'Machine: *ARM'
	@echo "test-cmake: host consumer ran, arm-none-eabi consumer linked: ok"

ARDUINO_DIR := $(BUILD)/arduino
ARDUINO_LIB := $(ARDUINO_DIR)/pepfap
arduino: include/pepfap.h $(PEPFAP_SRCS)
	@rm -rf $(ARDUINO_LIB) && mkdir -p $(ARDUINO_LIB)/src
	sed -e 's|@VERSION@|$(PEPFAP_VERSION_STR)|' packaging/arduino/library.properties.in > $(ARDUINO_LIB)/library.properties
	cp LICENSE README.md $(ARDUINO_LIB)/
	cp $(PUBLIC_HEADERS) $(patsubst ./%,%,$(PEPFAP_SRCS)) $(wildcard src/*.h) $(ARDUINO_LIB)/src/
	cp -r packaging/arduino/examples $(ARDUINO_LIB)/
	cd $(ARDUINO_DIR) && rm -f pepfap-$(PEPFAP_VERSION_STR).zip && \
	  python3 -c 'import shutil; shutil.make_archive("pepfap-$(PEPFAP_VERSION_STR)", "zip", ".", "pepfap")'
	@echo "arduino: $(ARDUINO_LIB) and $(ARDUINO_DIR)/pepfap-$(PEPFAP_VERSION_STR).zip"

ARDUINO_HW := /usr/share/arduino/hardware
test-arduino: arduino
	@set -e; for ex in ServoFace FbaSerial; do \
	  rm -rf $(ARDUINO_DIR)/build-$$ex && mkdir -p $(ARDUINO_DIR)/build-$$ex; \
	  arduino-builder -compile -hardware $(ARDUINO_HW) -hardware /usr/share/arduino-builder \
	    -tools /usr/share/arduino-builder -libraries $(abspath $(ARDUINO_DIR)) -fqbn arduino:avr:uno \
	    -build-path $(abspath $(ARDUINO_DIR))/build-$$ex \
	    -prefs=compiler.c.extra_flags=-DDECIMAL_DIG=9 -prefs=compiler.cpp.extra_flags=-DDECIMAL_DIG=9 \
	    $(ARDUINO_LIB)/examples/$$ex/$$ex.ino > $(ARDUINO_DIR)/build-$$ex.log 2>&1 \
	    || { cat $(ARDUINO_DIR)/build-$$ex.log; exit 1; }; \
	  grep 'Sketch uses\|Global variables' $(ARDUINO_DIR)/build-$$ex.log | sed "s/^/$$ex: /"; \
	  test -s $(ARDUINO_DIR)/build-$$ex/$$ex.ino.hex; \
	done
	@echo "test-arduino: ServoFace and FbaSerial built for the Uno: ok"

check-platformio:
	python3 tests/consumer/check_library_json.py library.json include/pepfap.h
	@echo "check-platformio: ok"

check-pepfap-mk:
	@set -e; for f in $(wildcard src/*.c); do \
	  case " $(patsubst ./%,%,$(PEPFAP_SRCS)) " in *" $$f "*) ;; \
	  *) echo "check-pepfap-mk: $$f is not in pepfap.mk"; exit 1;; esac; done
	$(MAKE) --no-print-directory -f tests/consumer/features.mk PEPFAP_DIR=$(CURDIR) OUT=$(abspath $(PKG_DIR))/features
	@echo "check-pepfap-mk: every source listed, every feature links alone: ok"

check-spdx:
	@bash scripts/add_spdx.sh --check

TEST_TARGETS += check-pepfap-mk check-spdx test-install test-cmake check-platformio test-arduino
CLEAN_FILES  +=
