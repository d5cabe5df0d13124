/* SPDX-License-Identifier: Zlib */
/* pepfap view: the live page server (cmd_view.c), also behind `pepfap listen ... --view`. */
#ifndef PEPFAP_VIEW_H
#define PEPFAP_VIEW_H

/* argv as given to `pepfap view` (argv[0] "view") or to `pepfap listen` with --view among the
 * arguments (from_listen 1: the listen defaults: stop when the stream ends, a file plays at
 * once, messages say "pepfap listen"). Returns the exit status. */
int view_main(int argc, char **argv, int from_listen);

#endif
