# SPDX-License-Identifier: Zlib
"""Checks library.json against what PlatformIO's library manifest needs (docs.platformio.org,
"library.json"): name, version (semver, equal to pepfap.h), description, keywords, license (an
SPDX id), frameworks/platforms, build.srcDir/includeDir that exist, headers that exist in the
include dir; then builds srcDir for AVR the way PlatformIO's library builder does (every .c in
srcDir with includeDir and srcDir on the path), so a source that needs another path fails."""
import json, os, re, subprocess, sys, tempfile

lib, header = sys.argv[1], sys.argv[2]
root = os.path.dirname(os.path.abspath(lib))
m = json.load(open(lib))
errors = []
for key in ("name", "version", "description", "keywords", "license", "frameworks", "platforms", "build"):
    if key not in m:
        errors.append("missing field " + key)
ver = re.search(r'#define PEPFAP_VERSION_STRING "([^"]+)"', open(header).read()).group(1)
if m.get("version") != ver:
    errors.append("version %r != pepfap.h %r" % (m.get("version"), ver))
if not re.fullmatch(r"\d+\.\d+\.\d+", m.get("version", "")):
    errors.append("version is not semver")
if m.get("license") != "Zlib":
    errors.append("license is not the SPDX id Zlib")
src = os.path.join(root, m["build"].get("srcDir", ""))
inc = os.path.join(root, m["build"].get("includeDir", ""))
for d in (src, inc):
    if not os.path.isdir(d):
        errors.append("no folder " + d)
for h in m.get("headers", []):
    if not os.path.isfile(os.path.join(inc, h)):
        errors.append("header %s not in includeDir" % h)
if errors:
    sys.exit("library.json: " + "; ".join(errors))
out = tempfile.mkdtemp()
for f in sorted(os.listdir(src)):
    if f.endswith(".c"):
        subprocess.run(["avr-gcc", "-mmcu=atmega328p", "-Os", "-c", "-I" + inc, "-I" + src,
                        os.path.join(src, f), "-o", os.path.join(out, f + ".o")], check=True)
print("library.json: fields ok, version %s, %d sources built for AVR" %
      (ver, len([f for f in os.listdir(src) if f.endswith(".c")])))
