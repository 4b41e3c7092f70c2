# gallery.mk -- `make gallery`: pictures of the shipped cases in docs/gallery/
# (issue 7), drawn with `sphsoil plot`.  Included from the Makefile, after
# its variables (BUILD, PROGRAM):
#
#   include gallery.mk
#
# The runs go to $(BUILD)/gallery/<case>.h5 and are kept, so a second
# `make gallery` only redraws (delete them, or `make gallery-clean`, to rerun
# after a solver change: they depend on the case files, not on the binary).
# compression_case1 takes about 3 s, compression_case2 about 20 s; the
# embankment (12250 particles, 95563 steps) about 7 minutes on 2 threads.  When
# cases/embankment.json does not run to the end, its pictures are skipped
# with a message and the gallery still succeeds.
#
#   GALLERY_THREADS  OpenMP threads of the runs (default 2)
#   GALLERY_X30_FRAME  frame of the x30 compression maps (default 5, see below)

GALLERY_DIR ?= docs/gallery
GALLERY_RUNS ?= $(BUILD)/gallery
GALLERY_THREADS ?= 2
GALLERY_PLOT = $(PROGRAM) plot
GALLERY_EMB_SIZE ?= 1400x480
# t = 1 s (frames every 0.05 s): the slip surfaces while the embankment is
# still on its foundation, before it slides off the foundation's end.
GALLERY_EMB_MID_FRAME ?= 20

# Fig. 4 of the paper shows the end of loading with displacements x30; that
# fits its misprinted 10 m specimen (0.5 % strain).  Our specimen is 1.0 m
# and ends at 5 % axial strain (docs/design.md section 3), where x30 would move the
# platen 1.5 m, through the base.  So the x30 maps show frame 5 (t = 0.5 s,
# 0.5 % strain, just past the peak stress) and the end of loading is drawn
# at true scale.
GALLERY_X30_FRAME ?= 5

.PHONY: gallery gallery-compression gallery-embankment gallery-seismic gallery-absorbing gallery-clean \
	gallery-web

gallery: gallery-compression gallery-embankment gallery-seismic gallery-absorbing

# A run that fails leaves no file behind, so the next make tries again.
$(GALLERY_RUNS)/%.h5: cases/%.json | $(PROGRAM)
	@mkdir -p $(dir $@)
	$(PROGRAM) run $< -o $@ --threads $(GALLERY_THREADS) --quiet || \
	  { rm -f $@ $(@:.h5=.xmf); exit 1; }

gallery-compression: $(GALLERY_RUNS)/compression_case1.h5 $(GALLERY_RUNS)/compression_case2.h5 \
		| $(PROGRAM)
	@mkdir -p $(GALLERY_DIR)
	for c in 1 2; do \
	  h5=$(GALLERY_RUNS)/compression_case$$c.h5; \
	  $(GALLERY_PLOT) $$h5 --field shear_strain --size 700x800 \
	    -o $(GALLERY_DIR)/compression_case$${c}_shear_strain.png || exit 1; \
	  $(GALLERY_PLOT) $$h5 --field shear_strain --magnify 30 --frame $(GALLERY_X30_FRAME) \
	    --size 700x800 -o $(GALLERY_DIR)/compression_case$${c}_shear_strain_x30.png || exit 1; \
	done
	$(GALLERY_PLOT) $(GALLERY_RUNS)/compression_case1.h5 $(GALLERY_RUNS)/compression_case2.h5 \
	  --series axial_displacement:volume_change -o $(GALLERY_DIR)/compression_volume_change.png
	$(GALLERY_PLOT) $(GALLERY_RUNS)/compression_case1.h5 $(GALLERY_RUNS)/compression_case2.h5 \
	  --series axial_displacement:axial_stress -o $(GALLERY_DIR)/compression_axial_stress.png

# The embankment's outcome is recorded in embankment.run ("finished" or the
# exit code), so a failed run is not retried until the case file changes.
$(GALLERY_RUNS)/embankment.run: cases/embankment.json | $(PROGRAM)
	@mkdir -p $(dir $@)
	@echo "gallery: running $< (long)"
	@if $(PROGRAM) run $< -o $(@:.run=.h5) --threads $(GALLERY_THREADS) --quiet; then \
	  echo finished > $@; \
	else \
	  rc=$$?; rm -f $(@:.run=.h5) $(@:.run=.xmf); echo "exit code $$rc" > $@; \
	fi

gallery-embankment: $(GALLERY_RUNS)/embankment.run | $(PROGRAM)
	@mkdir -p $(GALLERY_DIR)
	@h5=$(GALLERY_RUNS)/embankment.h5; \
	if [ "$$(cat $<)" = finished ] && [ -f $$h5 ]; then \
	  for f in plastic_strain displacement; do \
	    $(GALLERY_PLOT) $$h5 --field $$f --frame 0 --size $(GALLERY_EMB_SIZE) \
	      -o $(GALLERY_DIR)/embankment_$${f}_start.png || exit 1; \
	    $(GALLERY_PLOT) $$h5 --field $$f --size $(GALLERY_EMB_SIZE) \
	      -o $(GALLERY_DIR)/embankment_$${f}_end.png || exit 1; \
	  done; \
	  $(GALLERY_PLOT) $$h5 --field plastic_strain --frame $(GALLERY_EMB_MID_FRAME) \
	    --size $(GALLERY_EMB_SIZE) -o $(GALLERY_DIR)/embankment_plastic_strain_mid.png || exit 1; \
	  $(GALLERY_PLOT) $$h5 --series time:crest_settlement,toe_displacement \
	    -o $(GALLERY_DIR)/embankment_displacements.png || exit 1; \
	else \
	  echo "gallery: cases/embankment.json did not run ($$(cat $<)); embankment pictures skipped"; \
	fi

# The factor of safety of the vertical cut (about 2 minutes: 7 trials) with
# the mechanism of its lowest failing trial, and the slope under the
# synthetic record with the Newmark displacement for its yield acceleration
# (design.md sections 2.19, 2.20; k_y from `sphsoil ky cases/slope_cphi.json`).
GALLERY_SLOPE_KY ?= 1.984
$(GALLERY_RUNS)/vertical_cut_fos.h5: cases/vertical_cut.json | $(PROGRAM)
	@mkdir -p $(dir $@)
	$(PROGRAM) fos $< -o $@ --range 1 1.8 --tolerance 0.02 --threads $(GALLERY_THREADS) || \
	  { rm -f $@ $(@:.h5=.xmf); exit 1; }

gallery-seismic: $(GALLERY_RUNS)/vertical_cut_fos.h5 $(GALLERY_RUNS)/slope_record.h5 | $(PROGRAM)
	@mkdir -p $(GALLERY_DIR)
	$(GALLERY_PLOT) $(GALLERY_RUNS)/vertical_cut_fos.h5 --field plastic_strain --size 900x420 \
	  -o $(GALLERY_DIR)/vertical_cut_mechanism.png
	$(PROGRAM) newmark $(GALLERY_RUNS)/slope_record.h5 --ky $(GALLERY_SLOPE_KY) --base-dir cases
	$(GALLERY_PLOT) $(GALLERY_RUNS)/slope_record.h5 --series time:crest_x,newmark_displacement \
	  -o $(GALLERY_DIR)/slope_record_newmark.png

# The embankment on the compliant base with free-field (periodic) sides
# (design.md section 2.21): the record run (about 3 minutes on 2 threads),
# its factor-of-safety search (`sphsoil run` of the strength_reduction
# case, 8 trials, about 10 minutes) with its mechanism, and the Newmark
# displacement for the yield acceleration of `sphsoil ky
# cases/embankment_seismic_fos.json --range 4 9.8 --tolerance 0.1` (8 trials,
# about 15 minutes).
GALLERY_EMB_SEISMIC_KY ?= 4.408
gallery-absorbing: $(GALLERY_RUNS)/embankment_seismic.h5 $(GALLERY_RUNS)/embankment_seismic_fos.h5 \
		| $(PROGRAM)
	@mkdir -p $(GALLERY_DIR)
	$(GALLERY_PLOT) $(GALLERY_RUNS)/embankment_seismic.h5 --field plastic_strain \
	  --size $(GALLERY_EMB_SIZE) -o $(GALLERY_DIR)/embankment_seismic_plastic_strain.png
	$(GALLERY_PLOT) $(GALLERY_RUNS)/embankment_seismic_fos.h5 --field plastic_strain \
	  --size $(GALLERY_EMB_SIZE) -o $(GALLERY_DIR)/embankment_seismic_fos_mechanism.png
	$(PROGRAM) newmark $(GALLERY_RUNS)/embankment_seismic.h5 --ky $(GALLERY_EMB_SEISMIC_KY) \
	  --direction +x --base-dir cases
	$(GALLERY_PLOT) $(GALLERY_RUNS)/embankment_seismic.h5 \
	  --series time:crest_x,foundation_x,newmark_displacement \
	  -o $(GALLERY_DIR)/embankment_seismic_newmark.png

gallery-clean:
	rm -rf $(GALLERY_RUNS)

# The web page of `sphsoil serve` with compression_case1 run to its end (5 s,
# about 10 s of wall time) and its plots, by the browser test
# (scripts/test_web_e2e.sh; needs chromium).  Not part of `gallery`, which
# must work without a browser.
gallery-web: | $(PROGRAM)
	@mkdir -p $(GALLERY_DIR)
	SPHSOIL_BIN=$(abspath $(PROGRAM)) ./scripts/test_web_e2e.sh --duration 0 \
	  --screenshot $(GALLERY_DIR)/web_page.png
