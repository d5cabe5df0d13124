/* SPDX-License-Identifier: Zlib */
/* Serial lines on POSIX hosts: open a tty raw at a baud rate, 8N1, no flow control. Used by
 * `pepfap listen` and by the host build of examples/serial_demo. */
#ifndef PEPFAP_TTY_H
#define PEPFAP_TTY_H

#include <stddef.h>

/* 1 if baud is one of the rates termios knows here (50 .. 4000000), else 0. */
int tty_baud_supported(unsigned long baud);

/* Puts fd in raw mode: 8 data bits, no parity, 1 stop bit, no flow control, no echo, no line
 * editing, reads return what has arrived (VMIN 1, VTIME 0); input and output speed baud.
 * 0 on success, -1 with errno set. */
int tty_set_raw(int fd, unsigned long baud);

/* Opens path (O_NOCTTY; O_RDONLY when for_reading, else O_WRONLY) and, if it is a terminal,
 * sets it raw at baud. A directory is refused. Returns the fd, or -1 with a message in err. */
int tty_open(const char *path, unsigned long baud, int for_reading, char *err, size_t err_size);

/* Writes all len bytes (retrying after EINTR and short writes). 0, or -1 with errno set. */
int tty_write_all(int fd, const void *data, size_t len);

/* Parses a baud argument ("115200"); 0 if it is not a supported rate. */
unsigned long tty_parse_baud(const char *text);

#endif
