/*
 * cli.h -- entry points of the sphsoil sub-commands that live in their own
 * files.  Each takes the arguments after the command name and returns the
 * process exit code.
 */
#ifndef SPHSOIL_CLI_H
#define SPHSOIL_CLI_H

#include "sphsoil.h"

int serve_main(int argc, char **argv); /* service/serve.c */
int plot_main(int argc, char **argv);  /* service/plot.c */
/* `sphsoil fos` (yield_acceleration 0) and `sphsoil ky` (1): service/fos.c */
int fos_main(int argc, char **argv, int yield_acceleration);
/* `sphsoil run` of a case with a strength_reduction stage: its search and
 * run-out into out; the exit code. */
int fos_run_case(const sphsoil_case *c, const char *case_path, const char *out, int threads,
                 int quiet);
/* `sphsoil newmark RESULT.h5 --ky K`: service/fos.c */
int newmark_main(int argc, char **argv);

/* SIGINT and SIGTERM to handler from now on (sigaction, no flags): run,
 * resume, fos and ky stop their search or run cleanly on either
 * (service/main.c). */
void cli_catch_stop_signals(void (*handler)(int));

#endif
