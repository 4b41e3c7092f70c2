/*
 * run_case.c -- the smallest complete use of the libsphsoil C API: load a
 * case, run it in chunks while reporting progress, write the results, and
 * read a series back.  From the repository root, against an installed
 * library (make install):
 *   cc -std=c99 examples/run_case.c $(pkg-config --cflags --libs sphsoil) -o run_case
 * or against the build tree (make):
 *   cc -std=c99 examples/run_case.c -Iinclude build/libsphsoil.a \
 *      $(pkg-config --libs hdf5 libcjson) -fopenmp -lm -o run_case
 * and run it as ./run_case cases/gravity_column.json gravity_column.h5
 */
#include <stdio.h>
#include <stdlib.h>

#include <sphsoil.h>

int main(int argc, char **argv)
{
  if (argc != 3) {
    fprintf(stderr, "usage: %s CASE.json OUT.h5\n", argv[0]);
    return 1;
  }
  sphsoil_case *c = NULL;
  if (sphsoil_case_from_file(argv[1], &c) != SPHSOIL_OK) {
    fprintf(stderr, "%s", c ? sphsoil_case_errmsg(c) : "out of memory\n");
    sphsoil_case_destroy(c);
    return 2;
  }
  char err[1024];
  sphsoil_sim *sim = NULL;
  sphsoil_status st = sphsoil_sim_create(c, &sim, err, sizeof err);
  sphsoil_case_destroy(c); /* the simulation keeps its own copy */
  if (st != SPHSOIL_OK) {
    fprintf(stderr, "%s\n", err);
    return 2;
  }
  sphsoil_sim_set_threads(sim, 2);
  if (sphsoil_sim_open_output(sim, argv[2]) != SPHSOIL_OK) {
    fprintf(stderr, "%s\n", sphsoil_sim_errmsg(sim));
    sphsoil_sim_destroy(sim);
    return 4;
  }
  while (!sphsoil_sim_finished(sim)) {
    st = sphsoil_sim_advance(sim, sphsoil_sim_time(sim) + 0.5, 0); /* half a second at a time */
    if (st != SPHSOIL_OK)
      break;
    sphsoil_progress p;
    sphsoil_sim_progress(sim, &p);
    printf("t = %.3f s, %3.0f %%, step %ld\n", p.time, 100 * p.fraction, p.step);
  }
  if (st != SPHSOIL_OK)
    fprintf(stderr, "%s\n", sphsoil_sim_errmsg(sim));
  sphsoil_sim_close_output(sim);
  double ke;
  if (sphsoil_sim_series_last(sim, "kinetic_energy", &ke) == SPHSOIL_OK)
    printf("final kinetic energy %.6g J/m, %s\n", ke, sphsoil_sim_stop_reason(sim));
  sphsoil_sim_destroy(sim);
  return st == SPHSOIL_OK ? 0 : 3;
}
