/* SPDX-License-Identifier: Zlib */
/* The small HTTP/SSE server of `pepfap view` (see httpd.h). */
#include "httpd.h"

#include <errno.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <unistd.h>

enum { ST_FREE = 0, ST_READ, ST_REPLY, ST_DRAIN, ST_STREAM };

static void client_close(httpd_t *h, httpd_client_t *c)
{
    (void)h;
    if (c->fd >= 0)
        close(c->fd);
    c->fd = -1;
    c->state = ST_FREE;
}

static int set_nonblock(int fd)
{
    int fl = fcntl(fd, F_GETFL);
    return fl < 0 ? -1 : fcntl(fd, F_SETFL, fl | O_NONBLOCK);
}

int httpd_open(httpd_t *h, const char *addr, unsigned port, unsigned max_clients, const char *page,
               size_t page_len, httpd_format_fn format, void *ctx, char *err, size_t err_size)
{
    struct addrinfo hints, *ai = NULL;
    struct sockaddr_storage ss;
    socklen_t sl = sizeof ss;
    char portstr[16], host[64], serv[16];
    int fd, one = 1, r;
    unsigned i;

    memset(h, 0, sizeof *h);
    h->listen_fd = -1;
    for (i = 0; i < HTTPD_MAX_CLIENTS; i++)
        h->clients[i].fd = -1;
    h->max_clients = max_clients < 1 ? 1 : max_clients > HTTPD_MAX_CLIENTS ? HTTPD_MAX_CLIENTS : max_clients;
    h->page = page;
    h->page_len = page_len;
    h->format = format;
    h->ctx = ctx;
    memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    hints.ai_flags = AI_NUMERICHOST | AI_NUMERICSERV | AI_PASSIVE;
    snprintf(portstr, sizeof portstr, "%u", port);
    if ((r = getaddrinfo(addr, portstr, &hints, &ai)) != 0 || !ai) {
        snprintf(err, err_size, "bad address %s (a numeric IPv4 or IPv6 address): %s", addr, gai_strerror(r));
        return -1;
    }
    fd = socket(ai->ai_family, SOCK_STREAM, 0);
    if (fd < 0) {
        snprintf(err, err_size, "socket: %s", strerror(errno));
        freeaddrinfo(ai);
        return -1;
    }
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (bind(fd, ai->ai_addr, ai->ai_addrlen) != 0 || listen(fd, 16) != 0 || set_nonblock(fd) != 0) {
        snprintf(err, err_size, "cannot listen on %s port %u: %s", addr, port, strerror(errno));
        close(fd);
        freeaddrinfo(ai);
        return -1;
    }
    freeaddrinfo(ai);
    if (getsockname(fd, (struct sockaddr *)&ss, &sl) != 0 ||
        getnameinfo((struct sockaddr *)&ss, sl, host, sizeof host, serv, sizeof serv,
                    NI_NUMERICHOST | NI_NUMERICSERV) != 0) {
        snprintf(err, err_size, "getsockname: %s", strerror(errno));
        close(fd);
        return -1;
    }
    snprintf(h->addr, sizeof h->addr, "%s", host);
    h->port = (unsigned)strtoul(serv, NULL, 10);
    h->listen_fd = fd;
    return 0;
}

void httpd_close(httpd_t *h)
{
    unsigned i;
    for (i = 0; i < HTTPD_MAX_CLIENTS; i++)
        if (h->clients[i].fd >= 0)
            client_close(h, &h->clients[i]);
    if (h->listen_fd >= 0)
        close(h->listen_fd);
    h->listen_fd = -1;
}

unsigned httpd_streams(const httpd_t *h)
{
    unsigned i, n = 0;
    for (i = 0; i < HTTPD_MAX_CLIENTS; i++)
        n += h->clients[i].fd >= 0 && h->clients[i].state == ST_STREAM;
    return n;
}

size_t httpd_pollfds(const httpd_t *h, struct pollfd *p, size_t cap)
{
    size_t n = 0;
    unsigned i;
    if (cap == 0)
        return 0;
    p[n].fd = h->listen_fd;
    p[n].events = POLLIN;
    p[n++].revents = 0;
    for (i = 0; i < HTTPD_MAX_CLIENTS && n < cap; i++) {
        const httpd_client_t *c = &h->clients[i];
        if (c->fd < 0)
            continue;
        p[n].fd = c->fd;
        p[n].events = POLLIN;
        if ((c->state == ST_REPLY || c->state == ST_STREAM) &&
            (c->out_off < c->out_len || c->body_off < c->body_len))
            p[n].events |= POLLOUT;
        p[n++].revents = 0;
    }
    return n;
}

/* ---- replies ---------------------------------------------------------------------------- */

/* A complete reply (header + a constant body), then the connection is closed. */
static void reply(httpd_t *h, httpd_client_t *c, int code, const char *reason, const char *type,
                  const char *body, size_t body_len)
{
    int n = snprintf(c->out, sizeof c->out,
                     "HTTP/1.1 %d %s\r\nContent-Type: %s\r\nContent-Length: %zu\r\n"
                     "Cache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\n"
                     "Connection: close\r\n\r\n",
                     code, reason, type, body_len);
    (void)h;
    c->out_len = n > 0 && (size_t)n < sizeof c->out ? (size_t)n : 0;
    c->out_off = 0;
    c->body = c->head_only ? NULL : body;
    c->body_len = c->head_only ? 0 : body_len;
    c->body_off = 0;
    c->state = ST_REPLY;
}

static void reply_text(httpd_t *h, httpd_client_t *c, int code, const char *reason, const char *text)
{
    reply(h, c, code, reason, "text/plain; charset=utf-8", text, strlen(text));
}

/* Formats the next event into c->out (the latest-frame slot drained): 1 if there is one. */
static int next_event(httpd_t *h, httpd_client_t *c)
{
    static const char frame_head[] = "event: frame\ndata: ", status_head[] = "event: status\ndata: ";
    httpd_event_t kind;
    const char *head;
    size_t hl, len;
    if (!c->pending)
        return 0;
    kind = (c->pending & HTTPD_EV_FRAME) ? HTTPD_EV_FRAME : HTTPD_EV_STATUS;
    c->pending = 0; /* a frame event carries the status too */
    for (;;) {
        head = kind == HTTPD_EV_FRAME ? frame_head : status_head;
        hl = strlen(head);
        len = h->format(h->ctx, c, kind, c->out + hl, sizeof c->out - hl - 2);
        if (len > 0 && len < sizeof c->out - hl - 2)
            break;
        if (kind == HTTPD_EV_STATUS)
            return 0;
        kind = HTTPD_EV_STATUS; /* no frame yet: the status alone */
    }
    memcpy(c->out, head, hl);
    c->out[hl + len] = '\n';
    c->out[hl + len + 1] = '\n';
    c->out_len = hl + len + 2;
    c->out_off = 0;
    c->out_is_frame = kind == HTTPD_EV_FRAME;
    c->out_stamp = h->stamp;
    return 1;
}

/* Writes what c has to write, without blocking. */
static void flush_client(httpd_t *h, httpd_client_t *c, double now)
{
    for (;;) {
        const char *data;
        size_t left;
        ssize_t n;
        if (c->out_off < c->out_len) {
            data = c->out + c->out_off;
            left = c->out_len - c->out_off;
        } else if (c->body_off < c->body_len) {
            data = c->body + c->body_off;
            left = c->body_len - c->body_off;
        } else if (c->state == ST_REPLY) {
            shutdown(c->fd, SHUT_WR); /* then read what the client still sends, so it is not reset */
            c->state = ST_DRAIN;
            return;
        } else if (c->state == ST_STREAM) {
            if (c->out_len && c->out_is_frame && c->lat_skip)
                c->lat_skip = 0; /* the frame current at connect time: not a latency sample */
            else if (c->out_len && c->out_is_frame) {
                c->frames_sent++;
                c->lat_last = now - c->out_stamp;
                h->lat_last = c->lat_last;
                h->lat_sum += c->lat_last;
                h->lat_n++;
                if (c->lat_last > h->lat_max)
                    h->lat_max = c->lat_last;
            }
            c->out_len = c->out_off = 0;
            c->out_is_frame = 0;
            if (!next_event(h, c))
                return;
            continue;
        } else
            return;
        n = send(c->fd, data, left, MSG_NOSIGNAL);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            if (errno != EAGAIN && errno != EWOULDBLOCK) {
                h->vanished++; /* EPIPE, ECONNRESET: the page went away mid-write */
                client_close(h, c);
            }
            return;
        }
        if (c->out_off < c->out_len)
            c->out_off += (size_t)n;
        else
            c->body_off += (size_t)n;
    }
}

/* ---- requests --------------------------------------------------------------------------- */

static int is_token_char(char ch)
{
    return ch >= 'A' && ch <= 'Z';
}

/* The request is complete in c->req (request line, headers, empty line): answers it. */
/* The request line "METHOD /target HTTP/1.x" of c->req, split in place: *target set, the query
 * string dropped. 0, or -1 if it is malformed. */
static int parse_request_line(httpd_client_t *c, char **target)
{
    char *line_end = strstr(c->req, "\r\n"), *sp1, *sp2, *q;
    size_t i, mlen, tlen;
    int bad = 0;
    if (!line_end && !(line_end = strchr(c->req, '\n')))
        return -1;
    *line_end = '\0';
    sp1 = strchr(c->req, ' ');
    sp2 = sp1 ? strchr(sp1 + 1, ' ') : NULL;
    if (!sp1 || !sp2 || strchr(sp2 + 1, ' '))
        return -1;
    mlen = (size_t)(sp1 - c->req);
    tlen = (size_t)(sp2 - sp1 - 1);
    if (mlen == 0 || mlen > 16 || tlen == 0 || sp1[1] != '/' ||
        (strcmp(sp2 + 1, "HTTP/1.1") != 0 && strcmp(sp2 + 1, "HTTP/1.0") != 0))
        bad = 1;
    for (i = 0; !bad && i < mlen; i++)
        bad = !is_token_char(c->req[i]);
    for (i = 0; !bad && i < tlen; i++)
        bad = (unsigned char)sp1[1 + i] <= 0x20 || (unsigned char)sp1[1 + i] >= 0x7f;
    if (bad)
        return -1;
    *sp1 = '\0';
    *sp2 = '\0';
    if ((q = strchr(sp1 + 1, '?')) != NULL)
        *q = '\0'; /* the query string is ignored */
    *target = sp1 + 1;
    return 0;
}

/* GET /frame: the current frame as JSON. */
static void reply_frame(httpd_t *h, httpd_client_t *c)
{
    /* The snapshot goes in the body part of out: the header is written in front of it. */
    static char snap[HTTPD_OUT_MAX];
    size_t len = h->format(h->ctx, NULL, HTTPD_EV_FRAME, snap, sizeof snap - 1);
    if (len == 0 || len >= sizeof snap - 1)
        len = (size_t)snprintf(snap, sizeof snap, "null");
    snap[len++] = '\n';
    /* copy: snap is shared by every client, and the write may take several polls */
    if (len < sizeof c->req) {
        memcpy(c->req, snap, len);
        reply(h, c, 200, "OK", "application/json", c->req, len);
    } else
        reply_text(h, c, 500, "Internal Server Error", "500 frame too large\n");
}

/* GET /events: the client becomes an event stream. */
static void start_stream(httpd_t *h, httpd_client_t *c, double now)
{
    int n, sndbuf = HTTPD_STREAM_SNDBUF;
    if (c->head_only) {
        reply(h, c, 200, "OK", "text/event-stream", "", 0);
        return;
    }
    n = snprintf(c->out, sizeof c->out,
                 "HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\n"
                 "X-Accel-Buffering: no\r\nConnection: keep-alive\r\n\r\nretry: 1000\n\n");
    c->out_len = (size_t)n;
    c->out_off = 0;
    c->body = NULL;
    c->body_len = c->body_off = 0;
    c->state = ST_STREAM;
    /* A small kernel buffer too (about 20 frames): what a slow page has not read yet is bounded
     * there as well, and the latest-frame slot takes over sooner. */
    setsockopt(c->fd, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
    c->out_is_frame = 0;
    c->lat_skip = 1;
    c->pending = HTTPD_EV_FRAME; /* a page that (re)connects starts at the current frame */
    h->streams++;
    flush_client(h, c, now);
}

static void handle_request(httpd_t *h, httpd_client_t *c, double now)
{
    char *target;
    h->requests++;
    if (parse_request_line(c, &target) != 0) {
        h->bad_requests++;
        reply_text(h, c, 400, "Bad Request", "400 bad request\n");
        return;
    }
    c->head_only = strcmp(c->req, "HEAD") == 0;
    if (strcmp(c->req, "GET") != 0 && !c->head_only) {
        h->bad_requests++;
        reply(h, c, 405, "Method Not Allowed", "text/plain; charset=utf-8", "405 only GET\n", 13);
        return;
    }
    if (strcmp(target, "/") == 0 || strcmp(target, "/index.html") == 0)
        reply(h, c, 200, "OK", "text/html; charset=utf-8", h->page, h->page_len);
    else if (strcmp(target, "/frame") == 0)
        reply_frame(h, c);
    else if (strcmp(target, "/events") == 0)
        start_stream(h, c, now);
    else {
        h->not_found++;
        reply_text(h, c, 404, "Not Found", "404 not found\n");
    }
}

static void read_client(httpd_t *h, httpd_client_t *c, double now)
{
    char sink[1024];
    ssize_t n;
    if (c->state != ST_READ) {
        /* A stream, a reply or a drain: whatever the client sends is read and thrown away; its
         * end (or an error) closes the connection. */
        for (;;) {
            n = recv(c->fd, sink, sizeof sink, 0);
            if (n > 0)
                continue;
            if (n < 0 && errno == EINTR)
                continue;
            if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK)) {
                if ((c->state == ST_REPLY || c->state == ST_STREAM) &&
                    (c->out_off < c->out_len || c->body_off < c->body_len))
                    h->vanished++; /* gone in the middle of a write */
                client_close(h, c);
            }
            return;
        }
    }
    for (;;) {
        size_t room = sizeof c->req - 1 - c->req_len;
        if (room == 0) {
            h->bad_requests++;
            reply_text(h, c, 400, "Bad Request", "400 request too large\n");
            flush_client(h, c, now);
            return;
        }
        n = recv(c->fd, c->req + c->req_len, room, 0);
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK))
            return;
        if (n <= 0) {
            client_close(h, c); /* gone before the request was complete */
            return;
        }
        if (memchr(c->req + c->req_len, '\0', (size_t)n)) {
            h->bad_requests++;
            c->req_len = 0;
            reply_text(h, c, 400, "Bad Request", "400 bad request\n");
            flush_client(h, c, now);
            return;
        }
        c->req_len += (size_t)n;
        c->req[c->req_len] = '\0';
        if (strstr(c->req, "\r\n\r\n") || strstr(c->req, "\n\n")) {
            handle_request(h, c, now);
            if (c->fd >= 0 && c->state == ST_REPLY)
                flush_client(h, c, now);
            return;
        }
    }
}

static void accept_clients(httpd_t *h, double now)
{
    static const char busy[] = "HTTP/1.1 503 Service Unavailable\r\nContent-Type: text/plain\r\n"
                               "Content-Length: 17\r\nConnection: close\r\n\r\n503 too many pages";
    int k;
    for (k = 0; k < 16; k++) { /* a bounded number per poll round */
        unsigned i, in_use = 0;
        httpd_client_t *slot = NULL;
        int fd = accept(h->listen_fd, NULL, NULL);
        if (fd < 0)
            return;
        for (i = 0; i < HTTPD_MAX_CLIENTS; i++) {
            if (h->clients[i].fd >= 0)
                in_use++;
            else if (!slot)
                slot = &h->clients[i];
        }
        if (in_use >= h->max_clients || !slot || set_nonblock(fd) != 0) {
            h->refused++;
            if (send(fd, busy, sizeof busy - 2, MSG_NOSIGNAL | MSG_DONTWAIT) < 0) {
                /* nothing more to do for it */
            }
            shutdown(fd, SHUT_WR);
            close(fd);
            continue;
        }
        memset(slot, 0, offsetof(httpd_client_t, req));
        slot->fd = fd;
        slot->state = ST_READ;
        slot->t_open = now;
        slot->req_len = 0;
        slot->req[0] = '\0';
        slot->out_len = slot->out_off = 0;
        slot->body = NULL;
        slot->body_len = slot->body_off = 0;
        slot->head_only = 0;
        slot->pending = 0;
        slot->out_is_frame = 0;
        slot->frames_sent = slot->dropped = 0;
        slot->lat_last = 0;
    }
}

void httpd_service(httpd_t *h, const struct pollfd *p, size_t n, double now)
{
    size_t k;
    unsigned i;
    int accept_ready = 0;
    for (k = 0; k < n; k++) {
        if (p[k].fd == h->listen_fd) {
            accept_ready = (p[k].revents & POLLIN) != 0;
            continue;
        }
        if (!p[k].revents)
            continue;
        for (i = 0; i < HTTPD_MAX_CLIENTS; i++) {
            httpd_client_t *c = &h->clients[i];
            if (c->fd != p[k].fd)
                continue;
            if (p[k].revents & (POLLIN | POLLHUP | POLLERR))
                read_client(h, c, now);
            if (c->fd >= 0 && (p[k].revents & POLLOUT))
                flush_client(h, c, now);
            break;
        }
    }
    /* Requests that never complete, replies or drains that never finish. */
    for (i = 0; i < HTTPD_MAX_CLIENTS; i++) {
        httpd_client_t *c = &h->clients[i];
        if (c->fd >= 0 && c->state != ST_STREAM && now - c->t_open > HTTPD_REQ_TIMEOUT)
            client_close(h, c);
    }
    /* Last, so that a descriptor closed above and reused by accept() gets no stale event. */
    if (accept_ready)
        accept_clients(h, now);
}

void httpd_publish(httpd_t *h, httpd_event_t kind, double now)
{
    unsigned i;
    for (i = 0; i < HTTPD_MAX_CLIENTS; i++) {
        httpd_client_t *c = &h->clients[i];
        if (c->fd < 0 || c->state != ST_STREAM)
            continue;
        if (kind == HTTPD_EV_FRAME && (c->pending & HTTPD_EV_FRAME))
            c->dropped++; /* the frame in its slot is superseded before it could be sent */
        c->pending |= (unsigned)kind;
        if (c->out_off >= c->out_len)
            flush_client(h, c, now);
    }
}
