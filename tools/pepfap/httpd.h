/* SPDX-License-Identifier: Zlib */
/*
 * A very small HTTP/1.1 server for `pepfap view`: one page, one Server-Sent Events stream and one
 * JSON snapshot, on POSIX sockets, driven by the caller's single-threaded poll() loop.
 *
 *   GET /          the page (a constant buffer, sent as is)
 *   GET /events    text/event-stream: the current frame at once, then every new one
 *   GET /frame     the current frame as one JSON object (tests, scripts)
 *   anything else  404; a request that is not HTTP or longer than HTTPD_REQ_MAX bytes: 400;
 *                  another method than GET/HEAD: 405; more than max_clients connections: 503.
 *
 * Every socket is non-blocking; writes use MSG_NOSIGNAL (a page that vanishes mid-write is just
 * closed) and the caller ignores SIGPIPE as well. A slow page never builds a queue: each client
 * holds at most the one event it is writing plus a "newer frame waiting" flag (its latest-frame
 * slot); when the write finishes, the newest frame at that moment is formatted and sent, and the
 * frames that came and went in between are counted as dropped for that client.
 */
#ifndef PEPFAP_HTTPD_H
#define PEPFAP_HTTPD_H

#include <poll.h>
#include <stddef.h>

#define HTTPD_REQ_MAX 4096      /* request line + headers; longer: 400 */
#define HTTPD_OUT_MAX 8192      /* one event (a frame is about 600 bytes of JSON) */
#define HTTPD_MAX_CLIENTS 64    /* hard bound of --max-clients */
#define HTTPD_REQ_TIMEOUT 5.0   /* seconds to send a complete request */
#define HTTPD_STREAM_SNDBUF 8192 /* SO_SNDBUF of an event stream (Linux doubles it) */

typedef enum { HTTPD_EV_FRAME = 1, HTTPD_EV_STATUS = 2 } httpd_event_t;

typedef struct {
    int fd;               /* -1: free slot */
    int state;            /* internal: reading, replying, streaming */
    double t_open;        /* when accepted */
    char req[HTTPD_REQ_MAX];
    size_t req_len;
    char out[HTTPD_OUT_MAX];
    size_t out_len, out_off;
    const char *body;     /* constant body after out (the page), not copied */
    size_t body_len, body_off;
    int head_only;        /* HEAD: no body */
    unsigned pending;     /* HTTPD_EV_* bits waiting in the latest-frame slot */
    int out_is_frame;     /* the event being written is a frame */
    int lat_skip;         /* the next frame is the one current at connect time (no latency) */
    double out_stamp;     /* its stamp (httpd_t.stamp when it was formatted) */
    unsigned long frames_sent, dropped; /* frames written / superseded before they could be */
    double lat_last;      /* seconds from the frame's stamp to its last byte written */
} httpd_client_t;

/* Writes the JSON text of the current frame (kind HTTPD_EV_FRAME) or of the status only
 * (HTTPD_EV_STATUS) for client c (NULL: a /frame snapshot) into buf; returns its length, 0 if
 * there is nothing to send (no frame yet), or cap or more if it did not fit (then nothing is sent). */
typedef size_t (*httpd_format_fn)(void *ctx, const httpd_client_t *c, httpd_event_t kind, char *buf,
                                  size_t cap);

typedef struct {
    int listen_fd;
    unsigned port;          /* the bound port (also when 0 was asked for) */
    char addr[64];          /* the bound address, as text */
    unsigned max_clients;
    httpd_client_t clients[HTTPD_MAX_CLIENTS];
    const char *page;
    size_t page_len;
    httpd_format_fn format;
    void *ctx;
    double stamp;           /* stamp of the current frame (set by the caller before publish) */
    /* counters */
    unsigned long requests, bad_requests, not_found, refused, streams, vanished;
    unsigned long lat_n;
    double lat_sum, lat_max, lat_last; /* frame stamp -> event's last byte written, all clients */
} httpd_t;

/* Binds addr:port (addr: a numeric IPv4 or IPv6 address; port 0: any free one) and listens.
 * 0, or -1 with a message in err. */
int httpd_open(httpd_t *h, const char *addr, unsigned port, unsigned max_clients, const char *page,
               size_t page_len, httpd_format_fn format, void *ctx, char *err, size_t err_size);

/* Puts the listening socket and every connection into p[] (at most cap entries); returns how many. */
size_t httpd_pollfds(const httpd_t *h, struct pollfd *p, size_t cap);

/* Handles what poll() reported for the entries httpd_pollfds() filled, then times out requests
 * that take too long. */
void httpd_service(httpd_t *h, const struct pollfd *p, size_t n, double now);

/* A new event for every stream: written at once where the client is idle, else kept in its
 * latest-frame slot. */
void httpd_publish(httpd_t *h, httpd_event_t kind, double now);

/* Number of open event streams. */
unsigned httpd_streams(const httpd_t *h);

void httpd_close(httpd_t *h);

#endif
