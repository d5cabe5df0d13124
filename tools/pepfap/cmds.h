/* SPDX-License-Identifier: Zlib */
/* pepfap host tool: one function per subcommand, each in its own cmd_*.c file.
 * Each returns the process exit status: 0 success, 1 failure while working, 2 usage error. */
#ifndef PEPFAP_CMDS_H
#define PEPFAP_CMDS_H

int cmd_fap(int argc, char **argv);     /* PEPs -> one-frame .fap or a table     (cmd_fap.c)    */
int cmd_encode(int argc, char **argv);  /* .fap -> .fba                          (cmd_encode.c) */
int cmd_decode(int argc, char **argv);  /* .fba -> .fap                          (cmd_decode.c) */
int cmd_info(int argc, char **argv);    /* per-frame statistics of an .fba       (cmd_info.c)   */
int cmd_listen(int argc, char **argv);  /* live stream from a tty or stdin       (cmd_listen.c) */
int cmd_servo(int argc, char **argv);   /* stream or .fap -> servo pulse widths  (cmd_servo.c)  */
int cmd_render(int argc, char **argv);  /* SVG / contact sheet / HTML animation  (cmd_render.c) */
int cmd_fit(int argc, char **argv);     /* FAP animation -> PEP track            (cmd_fit.c)    */
int cmd_calibrate(int argc, char **argv); /* fit the open coefficients to references (cmd_calibrate.c) */
int cmd_fidelity(int argc, char **argv);  /* presets against reference frames     (cmd_calibrate.c) */
int cmd_editor(int argc, char **argv);  /* writes the expression editor page     (cmd_editor.c) */
int cmd_view(int argc, char **argv);    /* live page server: stream -> browser   (cmd_view.c)   */

#endif
