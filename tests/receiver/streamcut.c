/* SPDX-License-Identifier: Zlib */
/*
 * Test streams for the receiver (mk/receiver.mk): copies an FBA stream, optionally damaged or
 * cut, so that the firmware under simavr / qemu and `pepfap servo` read the very same bytes.
 *   streamcut IN OUT [--damage K] [--cut N]
 *   --damage K   flips the bits of the middle byte of every K-th piece (a piece starts at a
 *                byte-aligned start code 00 00 01 xx): a CRC error per damaged frame
 *   --cut N      keeps the first N pieces and the 4 bytes of the next start code: the sender
 *                stops without an end code (the last frame is complete: its CRC has arrived)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int is_start(const unsigned char *d, size_t i, size_t n)
{
    return i + 3 < n && d[i] == 0 && d[i + 1] == 0 && d[i + 2] == 1;
}

int main(int argc, char **argv)
{
    static unsigned char d[1u << 22];
    size_t n, i, piece = 0, start = 0, out_len;
    long damage = 0, cut = -1;
    int a;
    FILE *f;
    if (argc < 3) {
        fprintf(stderr, "usage: streamcut IN OUT [--damage K] [--cut N]\n");
        return 2;
    }
    for (a = 3; a + 1 < argc; a += 2) {
        if (strcmp(argv[a], "--damage") == 0)
            damage = atol(argv[a + 1]);
        else if (strcmp(argv[a], "--cut") == 0)
            cut = atol(argv[a + 1]);
        else {
            fprintf(stderr, "streamcut: unknown option %s\n", argv[a]);
            return 2;
        }
    }
    f = fopen(argv[1], "rb");
    if (!f) {
        fprintf(stderr, "streamcut: cannot open %s\n", argv[1]);
        return 1;
    }
    n = fread(d, 1, sizeof d, f);
    fclose(f);
    out_len = n;
    /* pieces: [start, next start code) */
    for (i = 1; i <= n; i++) {
        if (i < n && !is_start(d, i, n))
            continue;
        if (damage > 0 && piece > 0 && piece % (size_t)damage == 0 && i - start > 12)
            d[start + (i - start) / 2] ^= 0xFFu;
        piece++;
        if (cut >= 0 && piece == (size_t)cut && i < n) {
            out_len = i + 4 <= n ? i + 4 : n;
            break;
        }
        start = i;
    }
    f = fopen(argv[2], "wb");
    if (!f || fwrite(d, 1, out_len, f) != out_len || fclose(f) != 0) {
        fprintf(stderr, "streamcut: cannot write %s\n", argv[2]);
        return 1;
    }
    return 0;
}
