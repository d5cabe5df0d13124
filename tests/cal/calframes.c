/* SPDX-License-Identifier: Zlib */
/* calframes: host helper for the calibration tests on qemu.
 *   calframes --record OUT.bin           the test record (hobby face, jaw 1050 + 10 in
 *                                        [1020, 1700], brow_r direction +1), raw bytes
 *   calframes --damage IN.bin OUT.bin    the same bytes with one bit of byte 7 flipped
 *   calframes --commands OUT.bin CMD...  command frames: R S D X P, W=FILE (a record), T=CH:US
 *   calframes --split IN.bin STREAM.bin  writes IN without the reply frames to STREAM.bin and
 *                                        prints each reply: "TYPE STATUS HEX-PAYLOAD"
 * Reply frames are recognised by their start code 00 00 01 B2 'p' 'c' and checked (CRC). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pepfap.h"

static size_t slurp(const char *path, uint8_t *buf, size_t size)
{
    FILE *f = fopen(path, "rb");
    size_t n;
    if (!f) {
        fprintf(stderr, "calframes: cannot open %s\n", path);
        exit(1);
    }
    n = fread(buf, 1, size, f);
    fclose(f);
    return n;
}

static void spit(const char *path, const uint8_t *buf, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(buf, 1, n, f) != n || fclose(f) != 0) {
        fprintf(stderr, "calframes: cannot write %s\n", path);
        exit(1);
    }
}

static int hexv(uint8_t c) { return c >= '0' && c <= '9' ? c - '0' : (c >= 'A' && c <= 'F' ? c - 'A' + 10 : -1); }

int main(int argc, char **argv)
{
    static uint8_t in[1 << 22], out[1 << 22];
    size_t n = 0, i, len;
    if (argc == 3 && strcmp(argv[1], "--record") == 0) {
        pepfap_servo_cal_t c;
        if (pepfap_servo_cal_defaults(&c, &pepfap_servo_hobby_face) != PEPFAP_OK)
            return 1;
        c.ch[0].neutral_us = 1050;
        c.ch[0].min_us = 1020;
        c.ch[0].max_us = 1700;
        c.ch[0].trim_us = 10;
        c.ch[2].direction = 1;
        len = pepfap_servo_cal_write(&c, out, sizeof out);
        spit(argv[2], out, len);
        return 0;
    }
    if (argc == 4 && strcmp(argv[1], "--damage") == 0) {
        len = slurp(argv[2], in, sizeof in);
        in[7] ^= 0x04;
        spit(argv[3], in, len);
        return 0;
    }
    if (argc >= 3 && strcmp(argv[1], "--commands") == 0) {
        for (i = 3; i < (size_t)argc; i++) {
            const char *a = argv[i];
            uint8_t p[PEPFAP_SERVO_CAL_BYTES_MAX + 8];
            size_t pl = 0;
            unsigned ch, us;
            if (a[0] == 'W' && a[1] == '=')
                pl = slurp(a + 2, p, sizeof p);
            else if (a[0] == 'T' && sscanf(a, "T=%u:%u", &ch, &us) == 2) {
                p[0] = (uint8_t)ch;
                p[1] = (uint8_t)(us & 0xFF);
                p[2] = (uint8_t)(us >> 8);
                pl = 3;
            }
            len = pepfap_servo_cmd_frame((uint8_t)a[0], p, pl, out + n, sizeof out - n);
            if (!len)
                return 1;
            n += len;
        }
        spit(argv[2], out, n);
        return 0;
    }
    if (argc == 4 && strcmp(argv[1], "--split") == 0) {
        len = slurp(argv[2], in, sizeof in);
        for (i = 0; i < len;) {
            if (i + 7 <= len && memcmp(in + i, "\0\0\1\xB2pc", 6) == 0) {
                uint8_t type = in[i + 6], p[512];
                size_t k = i + 7, pn = 0;
                uint16_t crc;
                while (k + 1 < len && in[k] != '\n' && hexv(in[k]) >= 0 && hexv(in[k + 1]) >= 0 && pn < sizeof p) {
                    p[pn++] = (uint8_t)(hexv(in[k]) << 4 | hexv(in[k + 1]));
                    k += 2;
                }
                if (k < len && in[k] == '\n' && pn >= 3) {
                    crc = pepfap_servo_cal_crc16(0xFFFF, &type, 1);
                    crc = pepfap_servo_cal_crc16(crc, p, pn - 2);
                    if (crc == (uint16_t)(p[pn - 2] << 8 | p[pn - 1])) {
                        size_t j;
                        printf("%c %d ", type, (int)(int8_t)p[0]);
                        for (j = 1; j < pn - 2; j++)
                            printf("%02X", p[j]);
                        printf("\n");
                        i = k + 1;
                        continue;
                    }
                }
            }
            out[n++] = in[i++];
        }
        spit(argv[3], out, n);
        return 0;
    }
    fprintf(stderr, "usage: see tests/cal/calframes.c\n");
    return 2;
}
