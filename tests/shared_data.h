/* SPDX-License-Identifier: Zlib */
/* The shared reference data as the tests read it: $PEPFAP_SHARED (the Makefile passes ../shared), else ref/.
 * One place for the folder lookup, for loading every shared .fap file, which six tests did alike, and for
 * the group fixture of the three that hold them all (test_fba_foreign.c, test_fba_roundtrip.c, test_fba_rx.c). */
#ifndef PEPFAP_TESTS_SHARED_DATA_H
#define PEPFAP_TESTS_SHARED_DATA_H

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fapfile.h"

#define SHARED_NAME_MAX 1100 /* a path below the shared folder */

static inline const char *shared_dir(void)
{
    const char *s = getenv("PEPFAP_SHARED");
    return s && *s ? s : "ref";
}

/* buf = <shared>/data/fap/<rel> */
static inline void shared_fap_path(char *buf, size_t size, const char *rel)
{
    snprintf(buf, size, "%s/data/fap/%s", shared_dir(), rel);
}

/* Loads every .fap file of data/fap/xface and data/fap/crystal-ttvs (in directory order) with the read
 * options o into files[0..max-1]; names[k] (if names is not NULL) gets file k's path. Returns the number
 * of files, or -1 (with a message on stderr) when a folder or a file cannot be read. */
static inline int shared_load_all(fapfile_t *files, size_t max, char (*names)[SHARED_NAME_MAX],
                                  const fapfile_read_opts_t *o)
{
    static const char *dirs[] = {"data/fap/xface", "data/fap/crystal-ttvs"};
    size_t d, n = 0;
    for (d = 0; d < 2; d++) {
        char path[512], name[SHARED_NAME_MAX];
        DIR *dir;
        struct dirent *de;
        snprintf(path, sizeof path, "%s/%s", shared_dir(), dirs[d]);
        dir = opendir(path);
        if (!dir) {
            fprintf(stderr, "cannot open %s (set PEPFAP_SHARED)\n", path);
            return -1;
        }
        while ((de = readdir(dir)) != NULL && n < max) {
            size_t len = strlen(de->d_name);
            if (len < 5 || strcmp(de->d_name + len - 4, ".fap") != 0)
                continue;
            snprintf(name, sizeof name, "%s/%s", path, de->d_name);
            if (fapfile_load(name, o, &files[n]) != 0) {
                fprintf(stderr, "cannot read %s\n", name);
                closedir(dir);
                return -1;
            }
            if (names)
                memcpy(names[n], name, sizeof name);
            n++;
        }
        closedir(dir);
    }
    return (int)n;
}

/* The group fixture of the tests that run over every shared file: the files, their paths, how many. */
#define SHARED_FILES_MAX 32
typedef struct {
    fapfile_t file[SHARED_FILES_MAX];
    char name[SHARED_FILES_MAX][SHARED_NAME_MAX];
    size_t n;
} shared_files_t;

/* For a group set-up: every shared .fap file into s with the read options o. Returns 0, or -1 when
 * fewer than the 10 files of the shared data (8 xface + 2 crystal-ttvs) could be read. */
static inline int shared_files_load(shared_files_t *s, const fapfile_read_opts_t *o)
{
    int n = shared_load_all(s->file, SHARED_FILES_MAX, s->name, o);
    s->n = n < 0 ? 0 : (size_t)n;
    return n >= 10 ? 0 : -1;
}

/* For the group tear-down. Returns 0. */
static inline int shared_files_free(shared_files_t *s)
{
    size_t i;
    for (i = 0; i < s->n; i++)
        fapfile_free(&s->file[i]);
    s->n = 0;
    return 0;
}

#endif
