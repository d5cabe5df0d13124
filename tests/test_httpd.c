/* SPDX-License-Identifier: Zlib */
/*
 * The live view's HTTP/SSE server (tools/pepfap/httpd.c), driven in-process: real loopback
 * sockets, the server's poll loop pumped by the test. Runs under ASan+UBSan too (make
 * unit-tests-san), so every malformed request below also goes through the sanitizers.
 * SIGPIPE keeps its default action here: a write to a page that vanished must not kill the
 * process on its own (MSG_NOSIGNAL), without the tool's SIG_IGN.
 * Expected replies are written by hand from RFC 9112 (request line: method SP target SP
 * HTTP-version) and the server's contract in httpd.h.
 */
#include <errno.h>
#include <netinet/in.h>
#include <poll.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "httpd.h"

static const char page[] = "<!DOCTYPE html><title>t</title>";

/* The event source: event number `current` with `pad` bytes of payload (0: no frame yet). */
static unsigned long current;
static size_t pad;

static size_t format(void *ctx, const httpd_client_t *c, httpd_event_t kind, char *buf, size_t cap)
{
    int n;
    (void)ctx;
    (void)c;
    if (kind == HTTPD_EV_FRAME && current == 0)
        return 0;
    if (kind == HTTPD_EV_STATUS)
        n = snprintf(buf, cap, "{\"status\":%lu}", current);
    else
        n = snprintf(buf, cap, "{\"seq\":%lu,\"pad\":\"%*s\"}", current, (int)pad, "");
    return n < 0 ? cap : (size_t)n;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec / 1e9;
}

/* Runs the server's loop for about ms milliseconds. */
static void pump(httpd_t *h, int ms)
{
    double end = now_s() + ms / 1000.0;
    do {
        struct pollfd p[1 + HTTPD_MAX_CLIENTS];
        size_t n = httpd_pollfds(h, p, sizeof p / sizeof p[0]);
        poll(p, (nfds_t)n, 5);
        httpd_service(h, p, n, now_s());
    } while (now_s() < end);
}

static int client(const httpd_t *h, int rcvbuf)
{
    struct sockaddr_in a;
    struct timeval tv = {0, 200000};
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    assert_true(fd >= 0);
    if (rcvbuf)
        setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons((uint16_t)h->port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    assert_int_equal(connect(fd, (struct sockaddr *)&a, sizeof a), 0);
    return fd;
}

/* What the server sent on fd, pumping it meanwhile, until it closes (or ms pass). */
static size_t exchange(httpd_t *h, int fd, const void *req, size_t len, char *out, size_t cap, int ms)
{
    size_t got = 0;
    double end = now_s() + ms / 1000.0;
    if (len)
        assert_int_equal(send(fd, req, len, MSG_NOSIGNAL), (ssize_t)len);
    while (now_s() < end && got + 1 < cap) {
        ssize_t n;
        pump(h, 2);
        n = recv(fd, out + got, cap - 1 - got, MSG_DONTWAIT);
        if (n == 0)
            break;
        if (n > 0)
            got += (size_t)n;
    }
    out[got] = '\0';
    return got;
}

static httpd_t server;

static int setup(void **state)
{
    char err[128];
    (void)state;
    current = 0;
    pad = 0;
    if (httpd_open(&server, "127.0.0.1", 0, 4, page, sizeof page - 1, format, NULL, err, sizeof err) != 0) {
        fprintf(stderr, "httpd_open: %s\n", err);
        return -1;
    }
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    httpd_close(&server);
    return 0;
}

static int status_of(const char *reply)
{
    int code = 0;
    if (sscanf(reply, "HTTP/1.1 %d ", &code) != 1)
        return 0;
    return code;
}

static int request_status(const char *req, size_t len)
{
    static char out[200000];
    int fd = client(&server, 0);
    exchange(&server, fd, req, len, out, sizeof out, 1000);
    close(fd);
    return status_of(out);
}

static void test_page_and_paths(void **state)
{
    static char out[8192];
    int fd;
    const char *body;
    (void)state;
    fd = client(&server, 0);
    exchange(&server, fd, "GET / HTTP/1.1\r\nHost: x\r\n\r\n", 27, out, sizeof out, 1000);
    close(fd);
    assert_int_equal(status_of(out), 200);
    assert_non_null(strstr(out, "Content-Type: text/html"));
    assert_non_null(strstr(out, "Content-Length: 31\r\n"));
    body = strstr(out, "\r\n\r\n");
    assert_non_null(body);
    assert_string_equal(body + 4, page);
    /* query strings are ignored; the same page */
    assert_int_equal(request_status("GET /?no3d HTTP/1.0\r\n\r\n", 23), 200);
    assert_int_equal(request_status("GET /nope HTTP/1.1\r\n\r\n", 22), 404);
    assert_int_equal(request_status("GET /events/ HTTP/1.1\r\n\r\n", 25), 404);
    assert_int_equal(request_status("DELETE / HTTP/1.1\r\n\r\n", 21), 405);
    /* /frame before any frame: null */
    fd = client(&server, 0);
    exchange(&server, fd, "GET /frame HTTP/1.1\r\n\r\n", 23, out, sizeof out, 1000);
    close(fd);
    assert_int_equal(status_of(out), 200);
    assert_string_equal(strstr(out, "\r\n\r\n") + 4, "null\n");
    assert_int_equal(server.not_found, 2);
}

#define B(text) {text, sizeof text - 1}
static void test_bad_requests(void **state)
{
    static const struct {
        const char *text;
        size_t len;
    } bad[] = {
        B("HELLO\r\n\r\n"),
        B("GET / HTTP/2.0\r\n\r\n"),
        B("GET x HTTP/1.1\r\n\r\n"),
        B("GET  / HTTP/1.1\r\n\r\n"),
        B("Get / HTTP/1.1\r\n\r\n"),
        B("GET / HTTP/1.1 x\r\n\r\n"),
        B("GET /\x7f HTTP/1.1\r\n\r\n"),
        B("GET / HTTP/1.1\r\nA: \0\r\n\r\n"),
        B("\r\n\r\n"),
        B("GETGETGETGETGETGETGET / HTTP/1.1\r\n\r\n"),
    };
    static char big[3 * HTTPD_REQ_MAX];
    size_t i;
    (void)state;
    for (i = 0; i < sizeof bad / sizeof bad[0]; i++)
        assert_int_equal(request_status(bad[i].text, bad[i].len), 400);
    /* no end of the header within HTTPD_REQ_MAX bytes: 400, and the client is not reset
     * before it could read it */
    memcpy(big, "GET / HTTP/1.1\r\nX: ", 19);
    memset(big + 19, 'a', sizeof big - 19);
    assert_int_equal(request_status(big, sizeof big), 400);
    assert_int_equal(server.bad_requests, sizeof bad / sizeof bad[0] + 1);
    /* and it goes on */
    assert_int_equal(request_status("GET / HTTP/1.1\r\n\r\n", 18), 200);
}

/* Every complete event in text: the number after "seq": of each, in order. */
static size_t parse_events(const char *text, unsigned long *seq, size_t cap)
{
    size_t n = 0;
    const char *p = text;
    while ((p = strstr(p, "event: frame\ndata: {\"seq\":")) != NULL) {
        const char *end = strstr(p, "\n\n");
        if (!end)
            break;
        if (n < cap)
            seq[n] = strtoul(p + 26, NULL, 10);
        n++;
        p = end + 2;
    }
    return n;
}

static void test_stream_and_slot(void **state)
{
    static char out[1 << 20];
    static unsigned long seq[4096];
    int fast, slow;
    size_t n, k;
    unsigned i;
    (void)state;
    current = 7; /* a frame exists before the page opens: it comes first */
    fast = client(&server, 0);
    exchange(&server, fast, "GET /events HTTP/1.1\r\n\r\n", 24, out, sizeof out, 100);
    assert_int_equal(status_of(out), 200);
    assert_non_null(strstr(out, "Content-Type: text/event-stream\r\n"));
    assert_non_null(strstr(out, "\r\n\r\nretry: 1000\n\nevent: frame\ndata: {\"seq\":7,"));
    /* a page that reads: every event, in order */
    for (i = 8; i <= 20; i++) {
        current = i;
        httpd_publish(&server, HTTPD_EV_FRAME, now_s());
        pump(&server, 1);
    }
    exchange(&server, fast, NULL, 0, out, sizeof out, 100);
    n = parse_events(out, seq, 4096);
    assert_int_equal(n, 13);
    for (k = 0; k < n; k++)
        assert_int_equal(seq[k], 8 + k);
    /* a page that does not read while 2000 events of 2 KB go out (4 MB): its backlog stays
     * bounded, the rest is counted as dropped, and once it reads it ends on the newest */
    slow = client(&server, 4096);
    exchange(&server, slow, "GET /events HTTP/1.1\r\n\r\n", 24, out, sizeof out, 50);
    pad = 2000;
    for (i = 21; i <= 2020; i++) {
        current = i;
        httpd_publish(&server, HTTPD_EV_FRAME, now_s());
        if (i % 50 == 0) {
            pump(&server, 1);
            exchange(&server, fast, NULL, 0, out, sizeof out, 1); /* the fast one keeps reading */
        }
    }
    {
        unsigned long dropped = 0;
        for (k = 0; k < HTTPD_MAX_CLIENTS; k++)
            if (server.clients[k].fd >= 0)
                dropped += server.clients[k].dropped;
        assert_true(dropped > 1500);
    }
    exchange(&server, slow, NULL, 0, out, sizeof out, 500);
    n = parse_events(out, seq, 4096);
    print_message("slow page: %zu of 2000 events\n", n);
    assert_true(n >= 1 && n < 400);
    assert_int_equal(seq[n - 1], 2020);
    for (k = 1; k < n; k++)
        assert_true(seq[k] > seq[k - 1]);
    assert_int_equal(httpd_streams(&server), 2);
    close(fast);
    close(slow);
    pump(&server, 50);
    assert_int_equal(httpd_streams(&server), 0);
}

static void test_bounded_clients_and_vanishing(void **state)
{
    static char out[65536];
    int fd[4], extra, k;
    struct linger lg = {1, 0};
    (void)state;
    current = 1;
    pad = 4000;
    for (k = 0; k < 4; k++) {
        fd[k] = client(&server, k == 3 ? 2048 : 0);
        exchange(&server, fd[k], "GET /events HTTP/1.1\r\n\r\n", 24, out, sizeof out, 30);
        assert_int_equal(status_of(out), 200);
    }
    assert_int_equal(httpd_streams(&server), 4);
    extra = client(&server, 0); /* max_clients is 4 */
    exchange(&server, extra, "GET / HTTP/1.1\r\n\r\n", 18, out, sizeof out, 300);
    close(extra);
    assert_true(status_of(out) == 503 || out[0] == '\0');
    assert_int_equal(server.refused, 1);
    /* the last page stops reading, fills its buffers, then resets mid-write */
    for (k = 0; k < 200; k++) {
        current++;
        httpd_publish(&server, HTTPD_EV_FRAME, now_s());
        pump(&server, 1);
    }
    setsockopt(fd[3], SOL_SOCKET, SO_LINGER, &lg, sizeof lg);
    close(fd[3]);
    for (k = 0; k < 50; k++) {
        current++;
        httpd_publish(&server, HTTPD_EV_FRAME, now_s());
        pump(&server, 2);
    }
    /* still here (SIGPIPE is at its default in this process), the page counted as vanished,
     * and the others are served */
    assert_int_equal(server.vanished, 1);
    assert_int_equal(httpd_streams(&server), 3);
    for (k = 0; k < 3; k++)
        close(fd[k]);
    assert_int_equal(request_status("GET / HTTP/1.1\r\n\r\n", 18), 200);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_page_and_paths, setup, teardown),
        cmocka_unit_test_setup_teardown(test_bad_requests, setup, teardown),
        cmocka_unit_test_setup_teardown(test_stream_and_slot, setup, teardown),
        cmocka_unit_test_setup_teardown(test_bounded_clients_and_vanishing, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
