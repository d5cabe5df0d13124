/* SPDX-License-Identifier: Zlib */
/* termios helpers: raw 8N1 at a given baud rate. */
#include "tty.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

typedef struct {
    unsigned long baud;
    speed_t code;
} baud_code_t;

static const baud_code_t bauds[] = {
    {50, B50},         {75, B75},         {110, B110},       {134, B134},       {150, B150},
    {200, B200},       {300, B300},       {600, B600},       {1200, B1200},     {1800, B1800},
    {2400, B2400},     {4800, B4800},     {9600, B9600},     {19200, B19200},   {38400, B38400},
#ifdef B57600
    {57600, B57600},
#endif
#ifdef B115200
    {115200, B115200},
#endif
#ifdef B230400
    {230400, B230400},
#endif
#ifdef B460800
    {460800, B460800},
#endif
#ifdef B500000
    {500000, B500000},
#endif
#ifdef B921600
    {921600, B921600},
#endif
#ifdef B1000000
    {1000000, B1000000},
#endif
#ifdef B2000000
    {2000000, B2000000},
#endif
#ifdef B4000000
    {4000000, B4000000},
#endif
};

static int baud_lookup(unsigned long baud, speed_t *code)
{
    size_t i;
    for (i = 0; i < sizeof bauds / sizeof bauds[0]; i++)
        if (bauds[i].baud == baud) {
            *code = bauds[i].code;
            return 1;
        }
    return 0;
}

int tty_baud_supported(unsigned long baud)
{
    speed_t code;
    return baud_lookup(baud, &code);
}

unsigned long tty_parse_baud(const char *text)
{
    unsigned long v = 0;
    const char *p;
    if (!text || !*text)
        return 0;
    /* digits only: no sign (strtoul would wrap "-1"), no spaces, no junk; every rate fits */
    for (p = text; *p; p++) {
        if (*p < '0' || *p > '9' || v > 100000000ul)
            return 0;
        v = v * 10u + (unsigned long)(*p - '0');
    }
    if (!tty_baud_supported(v))
        return 0;
    return v;
}

int tty_set_raw(int fd, unsigned long baud)
{
    struct termios t;
    speed_t code;
    if (!baud_lookup(baud, &code)) {
        errno = EINVAL;
        return -1;
    }
    if (tcgetattr(fd, &t) != 0)
        return -1;
    /* cfmakeraw() by hand (it is not POSIX): no input processing, no output processing, no
     * echo or canonical mode, 8 bits, no parity. */
    t.c_iflag &= (tcflag_t) ~(IGNBRK | BRKINT | PARMRK | ISTRIP | INLCR | IGNCR | ICRNL | IXON | IXOFF |
                              IXANY | INPCK);
    t.c_oflag &= (tcflag_t)~OPOST;
    t.c_lflag &= (tcflag_t) ~(ECHO | ECHONL | ICANON | ISIG | IEXTEN);
    t.c_cflag &= (tcflag_t) ~(CSIZE | PARENB | CSTOPB);
#ifdef CRTSCTS
    t.c_cflag &= (tcflag_t)~CRTSCTS;
#endif
    t.c_cflag |= CS8 | CREAD | CLOCAL;
    t.c_cc[VMIN] = 1;
    t.c_cc[VTIME] = 0;
    if (cfsetispeed(&t, code) != 0 || cfsetospeed(&t, code) != 0)
        return -1;
    if (tcsetattr(fd, TCSANOW, &t) != 0)
        return -1;
    return 0;
}

int tty_open(const char *path, unsigned long baud, int for_reading, char *err, size_t err_size)
{
    /* Reading: O_NONBLOCK so that the open itself never blocks (a FIFO nobody writes yet, a
     * modem line without carrier); the caller polls with its --timeout. The descriptor is made
     * blocking again right after (reads follow poll()). */
    int fd = open(path, (for_reading ? O_RDONLY | O_NONBLOCK : O_WRONLY) | O_NOCTTY);
    struct stat st;
    if (fd < 0) {
        snprintf(err, err_size, "cannot open %s: %s", path, strerror(errno));
        return -1;
    }
    if (for_reading) {
        int fl = fcntl(fd, F_GETFL);
        if (fl != -1)
            (void)fcntl(fd, F_SETFL, fl & ~O_NONBLOCK);
    }
    if (fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) { /* open(O_RDONLY) accepts a directory */
        snprintf(err, err_size, "cannot open %s: %s", path, strerror(EISDIR));
        close(fd);
        return -1;
    }
    if (isatty(fd) && tty_set_raw(fd, baud) != 0) {
        snprintf(err, err_size, "cannot set %s to %lu baud 8N1 raw: %s", path, baud, strerror(errno));
        close(fd);
        return -1;
    }
    return fd;
}

int tty_write_all(int fd, const void *data, size_t len)
{
    const unsigned char *p = data;
    while (len > 0) {
        ssize_t n = write(fd, p, len);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            return -1;
        }
        p += n;
        len -= (size_t)n;
    }
    return 0;
}
