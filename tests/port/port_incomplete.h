/* SPDX-License-Identifier: Zlib */
/* A port configuration that places tables in flash but forgets the readers: pepfap_port.h must
 * refuse it (#error), since tables in a special section read as plain memory would be garbage. */
#define PEPFAP_FLASH __attribute__((section(".pepfap_flash")))
