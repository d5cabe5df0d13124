/* SPDX-License-Identifier: Zlib */
/* The CRC of the integrity field (SPEC.md), shared by encoder and decoder. */
#include "fba_internal.h"
#include "pepfap_tables.h"

/* ---- CRC-16/CCITT-FALSE -------------------------------------------------------------------- */
/* crc_nibble_tab[k] = k << 12 shifted through 4 steps of poly 0x1021. */
static const uint16_t crc_nibble_tab[16] PEPFAP_FLASH = {
    0x0000, 0x1021, 0x2042, 0x3063, 0x4084, 0x50A5, 0x60C6, 0x70E7,
    0x8108, 0x9129, 0xA14A, 0xB16B, 0xC18C, 0xD1AD, 0xE1CE, 0xF1EF};

uint16_t fba_crc16_byte(uint16_t crc, uint8_t byte)
{
    /* Two nibble steps: crc = (crc << 4) ^ T[top nibble of crc ^ data nibble], T[k] the CRC of
     * nibble k; the same result as the bitwise loop, for 32 bytes of flash. */
    unsigned k;
    k = ((unsigned)(crc >> 12) ^ ((unsigned)byte >> 4)) & 0xFu;
    crc = (uint16_t)((uint16_t)(crc << 4) ^ PEPFAP_RD_U16(&crc_nibble_tab[k]));
    k = ((unsigned)(crc >> 12) ^ (unsigned)byte) & 0xFu;
    crc = (uint16_t)((uint16_t)(crc << 4) ^ PEPFAP_RD_U16(&crc_nibble_tab[k]));
    return crc;
}

uint16_t fba_crc16(uint16_t crc, const uint8_t *data, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        crc = fba_crc16_byte(crc, data[i]);
    return crc;
}
