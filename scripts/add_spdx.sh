#!/usr/bin/env bash
# SPDX-License-Identifier: Zlib
# Adds the licence line to every source file that lacks one (idempotent): a first-line comment in
# the file's own syntax, after a #! line. With --check it changes nothing and fails if a file
# lacks the line (make check-spdx).
set -euo pipefail
cd "$(dirname "$0")/.."
check=0; [ "${1:-}" = --check ] && check=1
missing=0; n=0
for f in $(git ls-files '*.c' '*.h' '*.py' '*.sh' '*.js' '*.mk' '*.ino' '*.ld' '*.awk' '*.css' \
             Makefile CMakeLists.txt '*/CMakeLists.txt' '*.cmake' .ci/run | grep -v '^ref/' | sort -u); do
    [ -f "$f" ] || continue
    n=$((n + 1))
    head -n 3 "$f" | grep -q 'SPDX-License-Identifier: Zlib' && continue
    if [ $check = 1 ]; then echo "check-spdx: no SPDX-License-Identifier line in $f"; missing=1; continue; fi
    case "$f" in
        *.c|*.h|*.ld|*.css) line='/* SPDX-License-Identifier: Zlib */' ;;
        *.js|*.ino) line='// SPDX-License-Identifier: Zlib' ;;
        *) line='# SPDX-License-Identifier: Zlib' ;;
    esac
    if head -n 1 "$f" | grep -q '^#!'; then
        { head -n 1 "$f"; echo "$line"; tail -n +2 "$f"; } > "$f.spdx"
    else
        { echo "$line"; cat "$f"; } > "$f.spdx"
    fi
    chmod --reference="$f" "$f.spdx"; mv "$f.spdx" "$f"
    echo "spdx: $f"
done
if [ $check = 1 ]; then
    [ $missing = 0 ] || exit 1
    echo "check-spdx: $n files name their licence: ok"
fi
