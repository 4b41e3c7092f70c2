/*
 * test_restart.c -- checkpoints and exact restart (docs/restart.md).
 *
 * Compression case 1 is run in child processes that are killed (SIGKILL,
 * raised by the child itself at a chosen moment: in the middle of the
 * steps, with series rows not yet flushed, and in the middle of writing a
 * checkpoint), each time resumed from the last checkpoint into the same
 * result file, on 1 and 2 threads; the finished file must hold every frame
 * and every series bit for bit as an uninterrupted run's.  A full disk
 * (RLIMIT_FSIZE, SIGXFSZ ignored) while writing a frame and while writing
 * a checkpoint stops the run with an error naming the file and leaves the
 * earlier frames and the last good checkpoint, from which the run then
 * finishes exactly.  The member list of the checkpoint covers the state.
 *
 * The children are forked before this process runs anything on two
 * threads (libgomp's thread pool does not survive a fork).
 */
#include <check.h>
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "checkpoint.h"
#include "testutil.h"

#define CASE1 "cases/compression_case1.json"

/* Bitwise equality of two result files: frames (time, step, every stored
 * field) and series (names and values). */
static void assert_same_results(const char *pa, const char *pb)
{
  char err[1024];
  sphsoil_result *a = NULL, *b = NULL;
  ck_assert_msg(sphsoil_result_open(pa, &a, err, sizeof err) == SPHSOIL_OK, "%s", err);
  ck_assert_msg(sphsoil_result_open(pb, &b, err, sizeof err) == SPHSOIL_OK, "%s", err);
  ck_assert_str_eq(sphsoil_result_stop_reason(a), sphsoil_result_stop_reason(b));
  const size_t nf = sphsoil_result_frame_count(a), n = sphsoil_result_particle_count(a);
  ck_assert_uint_eq(nf, sphsoil_result_frame_count(b));
  ck_assert_uint_eq(n, sphsoil_result_particle_count(b));
  double *va = malloc(4 * n * sizeof *va), *vb = malloc(4 * n * sizeof *vb);
  ck_assert(va && vb);
  for (size_t f = 0; f < nf; f++) {
    double ta, tb;
    long sa, sb;
    ck_assert(sphsoil_result_frame_time(a, f, &ta, &sa) == SPHSOIL_OK);
    ck_assert(sphsoil_result_frame_time(b, f, &tb, &sb) == SPHSOIL_OK);
    ck_assert_msg(memcmp(&ta, &tb, sizeof ta) == 0 && sa == sb, "frame %zu: time/step differ", f);
    for (size_t i = 0; i < sphsoil_field_count(); i++) {
      const char *name = sphsoil_field_name(i);
      if (!sphsoil_field_stored(name))
        continue;
      const size_t k = (size_t)sphsoil_field_components(name);
      ck_assert(sphsoil_result_read_field(a, f, name, va, 4 * n) == SPHSOIL_OK);
      ck_assert(sphsoil_result_read_field(b, f, name, vb, 4 * n) == SPHSOIL_OK);
      ck_assert_msg(memcmp(va, vb, k * n * sizeof *va) == 0, "frame %zu field %s differs", f, name);
    }
  }
  free(va);
  free(vb);
  const size_t ns = sphsoil_result_series_count(a), len = sphsoil_result_series_length(a);
  ck_assert_uint_eq(ns, sphsoil_result_series_count(b));
  ck_assert_uint_eq(len, sphsoil_result_series_length(b));
  ck_assert_uint_gt(len, 100);
  double *sa = malloc(len * sizeof *sa), *sb = malloc(len * sizeof *sb);
  ck_assert(sa && sb);
  for (size_t i = 0; i < ns; i++) {
    const char *name = sphsoil_result_series_name(a, i);
    ck_assert_str_eq(name, sphsoil_result_series_name(b, i));
    ck_assert(sphsoil_result_read_series(a, name, sa, len) == SPHSOIL_OK);
    ck_assert(sphsoil_result_read_series(b, name, sb, len) == SPHSOIL_OK);
    ck_assert_msg(memcmp(sa, sb, len * sizeof *sa) == 0, "series %s differs", name);
  }
  free(sa);
  free(sb);
  sphsoil_result_close(a);
  sphsoil_result_close(b);
}

/* What a child does before it dies. */
typedef enum { DIE_AT_TIME, DIE_IN_CHECKPOINT, FULL_DISK_FRAME, FULL_DISK_CHECKPOINT } death;

static off_t file_size(const char *path)
{
  struct stat st;
  return stat(path, &st) == 0 ? st.st_size : -1;
}

/* In a child: start (fresh: from the case, else from the checkpoint) on
 * `threads` threads, run to t_die, then die as `how` says.  Exit codes:
 * 0 finished (t_die past the end), 9 by SIGKILL, 40 + the status of the
 * advance that failed on the full disk, 2 setup failure. */
static int child_run(int fresh, const char *h5, const char *ckpt, int threads, double t_die,
                     death how, char *stop_reason, size_t len)
{
  int pfd[2];
  if (pipe(pfd) != 0)
    return -1;
  const pid_t pid = fork();
  if (pid == 0) {
    close(pfd[0]);
    char err[1024];
    sphsoil_sim *s = NULL;
    if (fresh) {
      sphsoil_case *c = NULL;
      if (sphsoil_case_from_file(CASE1, &c) != SPHSOIL_OK ||
          sphsoil_sim_create(c, &s, err, sizeof err) != SPHSOIL_OK ||
          sphsoil_sim_open_output(s, h5) != SPHSOIL_OK ||
          sphsoil_sim_set_checkpoint(s, ckpt, 0.4, 0.0) != SPHSOIL_OK)
        _exit(2);
      sphsoil_case_destroy(c);
    } else if (sphsoil_sim_create_from_checkpoint(ckpt, NULL, &s, err, sizeof err) != SPHSOIL_OK ||
               sphsoil_sim_resume_output(s, h5, h5) != SPHSOIL_OK) {
      _exit(2);
    }
    sphsoil_sim_set_threads(s, threads);
    if (how == FULL_DISK_FRAME || how == FULL_DISK_CHECKPOINT) {
      if (sphsoil_sim_advance(s, t_die, 0) != SPHSOIL_OK)
        _exit(2);
      /* the disk is full from here: room for about one more frame of the
       * result file, or (frames far apart) none for the next checkpoint */
      struct rlimit rl;
      const off_t now = file_size(h5);
      rl.rlim_cur = rl.rlim_max = (rlim_t)(how == FULL_DISK_FRAME ? now + 60000 : now + 40000);
      signal(SIGXFSZ, SIG_IGN);
      if (setrlimit(RLIMIT_FSIZE, &rl) != 0)
        _exit(2);
      /* the next checkpoint before the next frame */
      if (how == FULL_DISK_CHECKPOINT &&
          sphsoil_sim_set_checkpoint(s, ckpt, 0.01, 0.0) != SPHSOIL_OK)
        _exit(2);
      const sphsoil_status st = sphsoil_sim_run(s);
      const char *why = sphsoil_sim_stop_reason(s);
      if (write(pfd[1], why, strlen(why)) < 0)
        _exit(2);
      sphsoil_sim_close_output(s);
      _exit(40 + (int)st);
    }
    if (sphsoil_sim_advance(s, t_die, 0) != SPHSOIL_OK)
      _exit(2);
    if (sphsoil_sim_finished(s)) {
      sphsoil_sim_destroy(s);
      _exit(0);
    }
    if (how == DIE_IN_CHECKPOINT) {
      /* the temporary file half written, as a kill in the write leaves it */
      if (ckpt_write(s, ckpt, 60000, err, sizeof err) != -2)
        _exit(2);
    }
    raise(SIGKILL);
    _exit(3);
  }
  close(pfd[1]);
  ssize_t got = read(pfd[0], stop_reason, len - 1);
  stop_reason[got > 0 ? got : 0] = '\0';
  close(pfd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFSIGNALED(status))
    return WTERMSIG(status);
  return WEXITSTATUS(status);
}

/* The uninterrupted run, on one thread (main, before the suite). */
static char *ref;

static int reference_run(const char *h5)
{
  sphsoil_case *c = NULL;
  sphsoil_sim *s = NULL;
  char err[1024];
  if (sphsoil_case_from_file(CASE1, &c) != SPHSOIL_OK ||
      sphsoil_sim_create(c, &s, err, sizeof err) != SPHSOIL_OK ||
      sphsoil_sim_open_output(s, h5) != SPHSOIL_OK || sphsoil_sim_run(s) != SPHSOIL_OK ||
      sphsoil_sim_close_output(s) != SPHSOIL_OK)
    return -1;
  sphsoil_case_destroy(c);
  sphsoil_sim_destroy(s);
  return 0;
}

static void remove_outputs(const char *h5, const char *ckpt)
{
  char b[4200];
  remove(h5);
  remove(ckpt);
  snprintf(b, sizeof b, "%s.tmp", ckpt);
  remove(b);
  snprintf(b, sizeof b, "%.*s.xmf", (int)(strlen(h5) - 3), h5);
  remove(b);
}

START_TEST(layout_covers_state)
{
  char err[512];
  ck_assert_msg(ckpt_layout_check(err, sizeof err) == 0, "%s", err);
}
END_TEST

/* A result file cut off (a copy of the first half): refused, saying so. */
START_TEST(truncated_file_is_cut_short)
{
  char *half = tu_tmpname(".h5"), err[1024];
  FILE *in = fopen(ref, "rb"), *out = fopen(half, "wb");
  ck_assert(in && out);
  const long len = (long)file_size(ref);
  char *buf = malloc((size_t)len);
  ck_assert(buf && fread(buf, 1, (size_t)len, in) == (size_t)len);
  ck_assert(fwrite(buf, 1, (size_t)len / 2, out) == (size_t)len / 2);
  fclose(in);
  fclose(out);
  free(buf);
  sphsoil_result *r = NULL;
  ck_assert_int_eq(sphsoil_result_open(half, &r, err, sizeof err), SPHSOIL_ERR_CUT_SHORT);
  ck_assert_ptr_null(r);
  ck_assert_msg(strstr(err, "cut short") && strstr(err, half), "%s", err);
  remove(half);
  free(half);
}
END_TEST

/* The case key asks for checkpoints next to the result file; a run
 * stopped by its caller is continued by `sphsoil resume` to the same end
 * (when SPHSOIL_BIN names the program, as under make check). */
START_TEST(case_key_and_sphsoil_resume)
{
  char *h5 = tu_tmpname(".h5"), ckpt[4200], err[1024];
  ck_assert(sphsoil_checkpoint_default_path(h5, ckpt, sizeof ckpt) == SPHSOIL_OK);
  ck_assert_str_eq(ckpt + strlen(ckpt) - 5, ".ckpt");
  ck_assert(strncmp(ckpt, h5, strlen(h5) - 3) == 0);
  sphsoil_case *c = tu_case_file(CASE1);
  ck_assert(sphsoil_case_set_number(c, "output.checkpoint_interval", 0.1) == SPHSOIL_OK);
  ck_assert(sphsoil_case_validate(c) == SPHSOIL_OK);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  ck_assert(sphsoil_sim_open_output(s, h5) == SPHSOIL_OK);
  ck_assert(sphsoil_sim_advance(s, 0.35, 0) == SPHSOIL_OK);
  sphsoil_sim_destroy(s); /* closes the file, "stopped"; the checkpoint stays */
  ck_assert_msg(file_size(ckpt) > 0, "no checkpoint %s", ckpt);
  ck_assert_msg(sphsoil_sim_create_from_checkpoint(ckpt, NULL, &s, err, sizeof err) == SPHSOIL_OK,
                "%s", err);
  double t;
  ck_assert(sphsoil_sim_resumed_from(s, &t, NULL) && t >= 0.3 && t < 0.35);
  sphsoil_sim_destroy(s);
  const char *bin = getenv("SPHSOIL_BIN");
  if (bin) {
    char cmd[9000];
    snprintf(cmd, sizeof cmd, "'%s' resume '%s' --threads 1 --quiet >/dev/null 2>&1", bin, h5);
    ck_assert_int_eq(system(cmd), 0);
    assert_same_results(ref, h5);
    ck_assert_msg(file_size(ckpt) < 0, "the finished run left its checkpoint");
  }
  remove_outputs(h5, ckpt);
  free(h5);
}
END_TEST

START_TEST(killed_and_resumed_is_exact)
{
  char *h5 = tu_tmpname(".h5"), *ckpt = tu_tmpname(".ckpt");
  char why[1024], tmp[4200];
  snprintf(tmp, sizeof tmp, "%s.tmp", ckpt);
  /* killed at 1.3 s (checkpoint at 1.2 s), at 2.05 s in a checkpoint
   * write (the one of 2.0 s is kept), at 2.5 s on two threads, then the
   * rest on one thread */
  ck_assert_int_eq(child_run(1, h5, ckpt, 1, 1.3, DIE_AT_TIME, why, sizeof why), SIGKILL);
  {
    /* the reader says that the file was cut short, and reads what it has */
    char err[1024];
    sphsoil_result *r = NULL;
    ck_assert_int_eq(sphsoil_result_open(h5, &r, err, sizeof err), SPHSOIL_ERR_CUT_SHORT);
    ck_assert_msg(strstr(err, "cut short") && strstr(err, h5), "%s", err);
    ck_assert_ptr_nonnull(r);
    ck_assert(sphsoil_result_cut_short(r));
    ck_assert_str_eq(sphsoil_result_stop_reason(r), "running");
    ck_assert_uint_ge(sphsoil_result_frame_count(r), 13);
    double t;
    long step;
    ck_assert(sphsoil_result_frame_time(r, 12, &t, &step) == SPHSOIL_OK);
    ck_assert(t > 1.1 && t < 1.3);
    sphsoil_result_close(r);
  }
  ck_assert_int_eq(child_run(0, h5, ckpt, 1, 2.05, DIE_IN_CHECKPOINT, why, sizeof why), SIGKILL);
  ck_assert_msg(file_size(tmp) > 0, "the half-written checkpoint %s is not there", tmp);
  {
    /* the kept checkpoint is the one of 2.0 s; a cut one is refused */
    char err[1024];
    sphsoil_sim *s = NULL;
    ck_assert_msg(sphsoil_sim_create_from_checkpoint(ckpt, NULL, &s, err, sizeof err) == SPHSOIL_OK,
                  "%s", err);
    double t;
    long step;
    ck_assert(sphsoil_sim_resumed_from(s, &t, &step));
    ck_assert(t >= 2.0 && t < 2.05);
    sphsoil_sim_destroy(s);
    ck_assert(sphsoil_sim_create_from_checkpoint(tmp, NULL, &s, err, sizeof err) == SPHSOIL_ERR_IO);
    ck_assert_ptr_null(s);
    ck_assert_msg(strstr(err, "incomplete"), "%s", err);
    /* a case other than the checkpoint's is refused */
    sphsoil_case *c = tu_case_file("cases/compression_case2.json");
    ck_assert(sphsoil_sim_create_from_checkpoint(ckpt, c, &s, err, sizeof err) == SPHSOIL_ERR_CASE);
    sphsoil_case_destroy(c);
  }
  ck_assert_int_eq(child_run(0, h5, ckpt, 2, 2.5, DIE_AT_TIME, why, sizeof why), SIGKILL);
  ck_assert_int_eq(child_run(0, h5, ckpt, 1, 1e9, DIE_AT_TIME, why, sizeof why), 0);
  ck_assert_msg(file_size(ckpt) < 0, "a finished run leaves no checkpoint");
  assert_same_results(ref, h5);
  remove_outputs(h5, ckpt);
  free(h5);
  free(ckpt);
}
END_TEST

START_TEST(full_disk_frame_and_checkpoint)
{
  char *h5 = tu_tmpname(".h5"), *ckpt = tu_tmpname(".ckpt");
  char why[1024], err[1024];
  /* a frame that does not fit: the run stops, saying so and naming the
   * file; the earlier frames and the checkpoint of 1.2 s are intact */
  const int rc = child_run(1, h5, ckpt, 1, 1.3, FULL_DISK_FRAME, why, sizeof why);
  ck_assert_msg(rc >= 40 && rc != 40, "exit %d (%s)", rc, why);
  ck_assert_msg(strncmp(why, "error: ", 7) == 0 && strstr(why, h5), "stop reason: %s", why);
  sphsoil_result *r = NULL;
  ck_assert_msg(sphsoil_result_open(h5, &r, err, sizeof err) == SPHSOIL_OK, "%s", err);
  ck_assert_uint_ge(sphsoil_result_frame_count(r), 14);
  {
    const size_t n = sphsoil_result_particle_count(r);
    double *v = malloc(4 * n * sizeof *v);
    ck_assert(sphsoil_result_read_field(r, 13, "stress", v, 4 * n) == SPHSOIL_OK);
    free(v);
  }
  sphsoil_result_close(r);
  /* a checkpoint that does not fit (frames far apart, the next checkpoint
   * larger than the room left): stopped, the last good one kept */
  ck_assert_int_eq(child_run(0, h5, ckpt, 1, 1.65, DIE_AT_TIME, why, sizeof why), SIGKILL);
  const int rc2 = child_run(0, h5, ckpt, 1, 1.7, FULL_DISK_CHECKPOINT, why, sizeof why);
  ck_assert_msg(rc2 >= 40 && rc2 != 40, "exit %d (%s)", rc2, why);
  ck_assert_msg(strncmp(why, "error: ", 7) == 0 && (strstr(why, ckpt) || strstr(why, h5)),
                "stop reason: %s", why);
  sphsoil_sim *s = NULL;
  ck_assert_msg(sphsoil_sim_create_from_checkpoint(ckpt, NULL, &s, err, sizeof err) == SPHSOIL_OK,
                "%s", err);
  sphsoil_sim_destroy(s);
  /* and the run finishes from it, exactly */
  ck_assert_int_eq(child_run(0, h5, ckpt, 1, 1e9, DIE_AT_TIME, why, sizeof why), 0);
  assert_same_results(ref, h5);
  remove_outputs(h5, ckpt);
  free(h5);
  free(ckpt);
}
END_TEST

int main(void)
{
  /* (tu_tmpname asserts, which only a test may) */
  const char *dir = getenv("TMPDIR");
  ref = malloc(4096);
  if (!ref)
    return EXIT_FAILURE;
  snprintf(ref, 4096, "%s/sphsoil-test-%ld-ref.h5", dir ? dir : "/tmp", (long)getpid());
  if (reference_run(ref)) {
    fprintf(stderr, "test_restart: the uninterrupted run of %s failed\n", CASE1);
    return EXIT_FAILURE;
  }
  Suite *s = suite_create("restart");
  TCase *tc = tcase_create("restart");
  tcase_set_timeout(tc, 900);
  tcase_add_test(tc, layout_covers_state);
  tcase_add_test(tc, truncated_file_is_cut_short);
  tcase_add_test(tc, case_key_and_sphsoil_resume);
  tcase_add_test(tc, killed_and_resumed_is_exact);
  tcase_add_test(tc, full_disk_frame_and_checkpoint);
  suite_add_tcase(s, tc);
  const int failed = tu_run_suite(s);
  remove_outputs(ref, "");
  free(ref);
  return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
