# libsphsoil -- plain Makefile.  Targets:
#   make            build/libsphsoil.so, build/libsphsoil.a, build/sphsoil
#   make check      build and run the Check test suites, then the Python
#                   package's pytest suite (what CI runs)
#   make asan       the test suites under AddressSanitizer + UBSan (build-asan/)
#   make bench      the benchmark program (not part of check)
#   make bench-loaded   issue 20's figures: threads beside a busy core,
#                   variants, service jobs (scripts/bench_loaded.sh; not in check)
#   make validate   long validation runs (not part of check)
#   make validate-restart   runs killed and resumed against uninterrupted
#                   ones (docs/restart.md; long, not part of check)
#   make test-web   the web page in headless Chromium (not part of check;
#                   skips when chromium is not installed)
#   make install PREFIX=/usr/local
#   make format-check
#   make check-scalar   the build without SIMD (SIMD=0) gives the default
#                       build's results (not part of check)
#   make SIMD=0     a build without intrinsics: the pair passes in portable C
#                   only (into build-scalar/ unless BUILD is given)
# Sources are picked up by wildcard: lib/*.c is the library, service/*.c the
# sphsoil program, tests/test_*.c one Check suite each, bench/*.c the bench.

PREFIX ?= /usr/local
SIMD ?= 1
ifeq ($(SIMD),0)
BUILD ?= build-scalar
SIMD_CFLAGS := -DSPHSOIL_SIMD=0
else
BUILD ?= build
SIMD_CFLAGS :=
endif
CC ?= cc
PKG_CONFIG ?= pkg-config

DEPS_LIB := hdf5 libcjson
DEPS_SVC := libmicrohttpd cairo fontconfig
DEPS_TEST := check gsl

PKG_CFLAGS := $(shell $(PKG_CONFIG) --cflags $(DEPS_LIB) $(DEPS_SVC) $(DEPS_TEST) 2>/dev/null)
LIB_LIBS := $(shell $(PKG_CONFIG) --libs $(DEPS_LIB) 2>/dev/null) -lm
SVC_LIBS := $(shell $(PKG_CONFIG) --libs $(DEPS_SVC) 2>/dev/null)
TEST_LIBS := $(shell $(PKG_CONFIG) --libs $(DEPS_TEST) 2>/dev/null)

# x86-64-v2 is the baseline on x86-64 (the SIMD pair passes are chosen at
# run time); other architectures take the compiler's default target.
ifneq ($(filter x86_64%,$(shell $(CC) -dumpmachine 2>/dev/null)),)
OPT ?= -O3 -march=x86-64-v2
else
OPT ?= -O3
endif
# Link-time optimisation, so that the material models' small functions
# inline into the stress loop; fat objects keep libsphsoil.a usable by a
# linker without LTO.  LTO= builds without.
LTO ?= -flto=auto -ffat-lto-objects
AR := gcc-ar
WARN := -Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes -Wno-unknown-pragmas
CFLAGS_ALL := -std=c99 -ffp-contract=off -D_XOPEN_SOURCE=700 $(OPT) -g $(WARN) -fPIC -fopenmp \
	-Iinclude -Ilib $(SIMD_CFLAGS) $(PKG_CFLAGS) $(EXTRA_CFLAGS)
LIB_CFLAGS := $(CFLAGS_ALL) $(LTO) -DSPHSOIL_BUILDING -fvisibility=hidden
LDFLAGS_ALL := -fopenmp -ffp-contract=off $(OPT) $(LTO) $(EXTRA_LDFLAGS)

LIB_SRC := $(wildcard lib/*.c)
SVC_SRC := $(wildcard service/*.c)
TEST_SRC := $(wildcard tests/test_*.c)
TEST_HELPER_SRC := $(filter-out $(TEST_SRC),$(wildcard tests/*.c))
BENCH_SRC := $(wildcard bench/*.c)

LIB_OBJ := $(LIB_SRC:%.c=$(BUILD)/obj/%.o)
SVC_OBJ := $(SVC_SRC:%.c=$(BUILD)/obj/%.o)
TEST_HELPER_OBJ := $(TEST_HELPER_SRC:%.c=$(BUILD)/obj/%.o)
TEST_BIN := $(TEST_SRC:tests/%.c=$(BUILD)/tests/%)
BENCH_BIN := $(BUILD)/sphsoil-bench

# Keep the objects make builds on the way to a test binary: deleted as
# intermediates, a later incremental or sanitizer build found a link rule
# without its object.
.SECONDARY:

STATIC := $(BUILD)/libsphsoil.a
SHARED := $(BUILD)/libsphsoil.so
PROGRAM := $(BUILD)/sphsoil

.PHONY: case-reference all check check-python check-scalar asan bench bench-loaded validate validate-restart \
	install clean format \
	format-check tests test-paraview test-web

all: $(STATIC) $(SHARED) $(PROGRAM) $(BUILD)/sphsoil.pc

# The kicks take an imposed velocity (two doubles in registers), which
# GCC's SLP vectoriser packs into one vector through the stack, a store
# forwarding stall: integrator.c is built without SLP.
$(BUILD)/obj/lib/integrator.o: LIB_CFLAGS += -fno-tree-slp-vectorize

$(BUILD)/obj/lib/%.o: lib/%.c
	@mkdir -p $(dir $@)
	$(CC) $(LIB_CFLAGS) -MMD -MP -c $< -o $@

$(BUILD)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -MMD -MP -c $< -o $@

$(STATIC): $(LIB_OBJ)
	@mkdir -p $(dir $@)
	rm -f $@
	$(AR) rcs $@ $^

$(SHARED): $(LIB_OBJ)
	$(CC) -shared -Wl,-soname,libsphsoil.so.0 $(LDFLAGS_ALL) -o $@ $^ $(LIB_LIBS)

$(PROGRAM): $(SVC_OBJ) $(STATIC)
	$(CC) $(LDFLAGS_ALL) -o $@ $(SVC_OBJ) $(STATIC) $(SVC_LIBS) $(LIB_LIBS) -lpthread

$(BUILD)/tests/%: $(BUILD)/obj/tests/%.o $(TEST_HELPER_OBJ) $(STATIC)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS_ALL) -o $@ $< $(TEST_HELPER_OBJ) $(STATIC) $(TEST_LIBS) $(LIB_LIBS) -lpthread

# The web page of `sphsoil serve` is compiled in: each file of service/web/
# becomes a byte array web_<file> (dots as _) in $(BUILD)/gen/web_files.h,
# which only service/web.c includes.
WEB_FILES := service/web/index.html service/web/app.js service/web/app.css
$(BUILD)/gen/web_files.h: $(WEB_FILES) Makefile
	@mkdir -p $(dir $@)
	@{ echo '/* generated by the Makefile from $(WEB_FILES); do not edit */'; \
	  for f in $(WEB_FILES); do \
	    echo "static const unsigned char web_$$(basename $$f | tr '.-' '__')[] = {"; \
	    od -An -v -tx1 $$f | sed 's/ *\([0-9a-f][0-9a-f]\)/0x\1,/g'; \
	    echo '};'; \
	  done; } > $@.tmp && mv $@.tmp $@
$(BUILD)/obj/service/web.o: $(BUILD)/gen/web_files.h
$(BUILD)/obj/service/web.o: CFLAGS_ALL += -I$(BUILD)/gen

# test_plot drives the renderer (service/render*.c), which needs cairo.
RENDER_OBJ := $(patsubst %.c,$(BUILD)/obj/%.o,$(wildcard service/render*.c))
$(BUILD)/tests/test_plot: $(BUILD)/obj/tests/test_plot.o $(RENDER_OBJ) $(TEST_HELPER_OBJ) $(STATIC)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS_ALL) -o $@ $< $(RENDER_OBJ) $(TEST_HELPER_OBJ) $(STATIC) $(TEST_LIBS) \
	  $(SVC_LIBS) $(LIB_LIBS) -lpthread

tests: $(TEST_BIN) $(PROGRAM)

# Each suite runs from the repository root (cases/ paths are relative).
# SPHSOIL_BIN lets the service tests start the program under test.
# The Python suite (check-python) follows the C suites.
check: tests $(SHARED)
	@fail=0; for t in $(TEST_BIN); do \
	  echo "== $$t"; \
	  SPHSOIL_BIN=$(abspath $(PROGRAM)) $$t || fail=1; \
	done; \
	if [ $$fail -ne 0 ]; then echo "FAILED"; exit 1; fi
	@$(MAKE) --no-print-directory check-python
	@echo "ALL TESTS PASSED"

# The Python package (python/) against this build: pytest with Debian's
# python3 (never a python3 earlier on PATH) and numpy.  Skipped, saying so,
# when numpy or pytest is missing, except under CI (CI=true), which installs
# them (scripts/install-deps.sh) and so must run it.  CHECK_PYTHON=0 skips
# it (the sanitizer build: an ASan library cannot be loaded into python3).
PYTHON ?= /usr/bin/python3
CHECK_PYTHON ?= 1
check-python: $(SHARED) $(PROGRAM)
	@echo "== python/tests (pytest, $(PYTHON))"
	@if [ "$(CHECK_PYTHON)" = 0 ]; then echo "SKIP python tests (CHECK_PYTHON=0)"; exit 0; fi; \
	if ! $(PYTHON) -c 'import numpy, pytest' 2>/dev/null; then \
	  if [ -n "$$CI" ]; then echo "FAILED: $(PYTHON) lacks numpy or pytest under CI"; exit 1; fi; \
	  echo "SKIP python tests: $(PYTHON) lacks numpy or pytest" \
	    "(apt-get install python3-numpy python3-pytest, or scripts/install-deps.sh)"; \
	  exit 0; \
	fi; \
	SPHSOIL_LIBRARY=$(abspath $(SHARED)) SPHSOIL_BUILD_DIR=$(abspath $(BUILD)) \
	  SPHSOIL_BIN=$(abspath $(PROGRAM)) PYTHONPATH=$(abspath python) \
	  $(PYTHON) -m pytest -q -p no:cacheprovider python/tests

asan:
	$(MAKE) BUILD=build-asan OPT="-O1 -fno-omit-frame-pointer" LTO= \
	  EXTRA_CFLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined" \
	  EXTRA_LDFLAGS="-fsanitize=address,undefined" CHECK_PYTHON=0 check

$(BENCH_BIN): $(BENCH_SRC:%.c=$(BUILD)/obj/%.o) $(STATIC)
	$(CC) $(LDFLAGS_ALL) -o $@ $(BENCH_SRC:%.c=$(BUILD)/obj/%.o) $(STATIC) $(LIB_LIBS)

bench: $(BENCH_BIN)
	$(BENCH_BIN)

# The figures of issue 20 on this machine: 1 thread against 2 with a
# CPU-bound process pinned beside the run, the pair variants at 1e5
# particles, compression case 1 with the default threads, two service jobs
# concurrent against sequential (scripts/bench_loaded.sh; not in check).
bench-loaded: $(BENCH_BIN) $(PROGRAM)
	SPHSOIL_BUILD_DIR=$(BUILD) ./scripts/bench_loaded.sh

# Compression case 1 and the periodic gravity column with this build and
# with SIMD=0 (in $(BUILD)-scalar/): every dataset of the two result files
# must be equal (h5diff, exact).
SCALAR_CASES := compression_case1 gravity_column
check-scalar: $(PROGRAM)
	$(MAKE) SIMD=0 BUILD=$(BUILD)-scalar $(BUILD)-scalar/sphsoil
	@d=$$(mktemp -d); fail=0; for c in $(SCALAR_CASES); do \
	  $(PROGRAM) run cases/$$c.json -o $$d/simd.h5 --quiet --threads 2 >/dev/null && \
	  $(BUILD)-scalar/sphsoil run cases/$$c.json -o $$d/scalar.h5 --quiet --threads 2 >/dev/null && \
	  h5diff $$d/simd.h5 $$d/scalar.h5 && echo "$$c: SIMD=0 gives the same results" || fail=1; \
	done; rm -rf $$d; exit $$fail

validate: all
	./scripts/validate.sh

# The restart demonstration (docs/restart.md): compression case 2 and the
# embankment at dx 0.2 m, each killed at 20 random moments (some inside a
# checkpoint write) and resumed, on 1 and 2 threads, against uninterrupted
# runs (h5diff, exact).  Long: not part of check.
RESTART_CASES ?= cases/compression_case2.json cases/embankment_dx02.json
validate-restart: $(PROGRAM)
	python3 scripts/validate_restart.py --bin $(PROGRAM) $(RESTART_CASES)

# The XDMF sidecars in ParaView, headless (scripts/test_paraview.sh); exit 0
# with "SKIP" when pvpython is not installed.
test-paraview: $(PROGRAM)
	SPHSOIL_BIN=$(abspath $(PROGRAM)) ./scripts/test_paraview.sh

# The page in a real browser (scripts/test_web_e2e.sh); exit 0 with "SKIP"
# when chromium is not installed.
test-web: $(PROGRAM)
	SPHSOIL_BIN=$(abspath $(PROGRAM)) ./scripts/test_web_e2e.sh

# The pkg-config file names the prefix it is installed under, so it is
# written by `install` (and a copy for PREFIX in build/).
define write_pc
	@mkdir -p $(dir $(1))
	@printf '%s\n' "prefix=$(PREFIX)" 'libdir=$${prefix}/lib' 'includedir=$${prefix}/include' '' \
	  'Name: sphsoil' 'Description: SPH elasto-plastic soil solver' \
	  'Version: 0.1.0' 'Requires.private: hdf5 libcjson' \
	  'Libs: -L$${libdir} -lsphsoil' 'Libs.private: -fopenmp -lm' \
	  'Cflags: -I$${includedir}' > $(1)
endef

$(BUILD)/sphsoil.pc: Makefile
	$(call write_pc,$@)

install: all
	install -d $(DESTDIR)$(PREFIX)/include $(DESTDIR)$(PREFIX)/lib/pkgconfig $(DESTDIR)$(PREFIX)/bin
	install -m 644 include/sphsoil.h $(DESTDIR)$(PREFIX)/include/
	install -m 644 $(STATIC) $(DESTDIR)$(PREFIX)/lib/
	install -m 755 $(SHARED) $(DESTDIR)$(PREFIX)/lib/libsphsoil.so.0
	ln -sf libsphsoil.so.0 $(DESTDIR)$(PREFIX)/lib/libsphsoil.so
	$(call write_pc,$(DESTDIR)$(PREFIX)/lib/pkgconfig/sphsoil.pc)
	install -m 755 $(PROGRAM) $(DESTDIR)$(PREFIX)/bin/

format:
	clang-format -i include/*.h lib/*.c lib/*.h service/*.c service/*.h tests/*.c tests/*.h bench/*.c 2>/dev/null || true

format-check:
	clang-format --dry-run --Werror include/*.h lib/*.[ch] service/*.[ch] tests/*.[ch] bench/*.c

# Regenerate the case reference in docs/cases.md from lib/schema.c.
case-reference: $(PROGRAM)
	python3 scripts/case_reference.py

clean:
	rm -rf build build-asan build-scalar

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)
include gallery.mk
