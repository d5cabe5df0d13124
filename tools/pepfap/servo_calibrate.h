/* SPDX-License-Identifier: Zlib */
/* pepfap servo --calibrate DEVICE (servo_calibrate.c), dispatched from cmd_servo.c. */
#ifndef PEPFAP_SERVO_CALIBRATE_H
#define PEPFAP_SERVO_CALIBRATE_H

/* argv as given to cmd_servo (argv[0] "servo"); exit status 0 / 1 / 2. */
int servo_calibrate(int argc, char **argv);

#endif
