# Thin wrapper around CMake. The two commands of the README are `./make.sh run` and
# `./make.sh test`: make.sh installs the Debian packages (make itself among them), then
# runs these targets:
#   run    build, run the coupled shock tube and the sinusoidal inlet (results + plots)
#   test   build, run the whole test suite (also under AddressSanitizer +
#          UndefinedBehaviorSanitizer), the out-of-tree plugin check, every benchmark
#          once briefly, and the scene fuzzer for a minute
BUILD ?= build
BUILD_SAN ?= build-sanitize
JOBS ?= $(shell nproc)
PELTON = $(BUILD)/bin/pelton --log-level warn
RESULTS ?= results
PYTHON ?= /usr/bin/python3

.PHONY: deps build run test check bench-smoke sanitize template fuzz clean

deps:
	@.ci/install-deps

build: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DPELTON_BUILD_BENCHMARKS=ON
	cmake --build $(BUILD) -j $(JOBS)

# The paper's coupled shock tube (800 particles + 200 FV cells) beside the SPH-only runs
# with 1000 and 5000 particles and the exact solution (figures 6 and 7 of the paper), then
# its sinusoidal inlet wave through the FV cells (figure 5), and the 2D strip shock tube's
# density and speed fields with its FV block outlined.
run: build
	$(PELTON) run share/scenes/shock_tube_coupled.toml --output $(RESULTS)/shock_tube_coupled
	$(PELTON) run share/scenes/shock_tube_sph.toml --output $(RESULTS)/shock_tube_sph_1000
	$(PELTON) run share/scenes/shock_tube_sph.toml --set domains.sph.particles=5000 --output $(RESULTS)/shock_tube_sph_5000
	$(PELTON) reference share/scenes/shock_tube_coupled.toml --output $(RESULTS)/shock_tube_exact.csv
	$(PYTHON) share/plot/plot_profiles.py --exact $(RESULTS)/shock_tube_exact.csv \
	  --xlim 0.47 0.53 --title "Shock tube, t = 10 us" --output $(RESULTS)/shock_tube_coupled.png \
	  "$(RESULTS)/shock_tube_coupled=coupled: 800 SPH-ALE + 200 FV" \
	  "$(RESULTS)/shock_tube_sph_1000=SPH-ALE 1000" "$(RESULTS)/shock_tube_sph_5000=SPH-ALE 5000"
	@echo "plot: $(RESULTS)/shock_tube_coupled.png"
	$(PELTON) run share/scenes/sinusoidal_inlet.toml --output $(RESULTS)/sinusoidal_inlet
	$(PELTON) run share/scenes/sinusoidal_inlet_sph.toml --output $(RESULTS)/sinusoidal_inlet_sph
	$(PELTON) reference share/scenes/sinusoidal_inlet.toml --output $(RESULTS)/sinusoidal_exact.csv
	$(PYTHON) share/plot/plot_profiles.py --exact $(RESULTS)/sinusoidal_exact.csv \
	  --title "Sinusoidal inlet, t = 0.62 ms: the wave crosses the FV cells on [0.45, 0.55]" \
	  --output $(RESULTS)/sinusoidal_inlet.png \
	  "$(RESULTS)/sinusoidal_inlet=coupled: 50 SPH-ALE + 50 FV" "$(RESULTS)/sinusoidal_inlet_sph=SPH-ALE 50"
	@echo "plot: $(RESULTS)/sinusoidal_inlet.png"
	$(PELTON) run share/scenes/shock_tube_2d_coupled.toml --output $(RESULTS)/shock_tube_2d_coupled
	$(PYTHON) share/plot/plot_fields.py $(RESULTS)/shock_tube_2d_coupled --xlim 0.4 0.6 \
	  --title "2D shock tube, t = 10 us: 400 x 80 SPH-ALE particles, 64 x 80 FV cells (outlined)" \
	  --output $(RESULTS)/shock_tube_2d_coupled.png
	@echo "plot: $(RESULTS)/shock_tube_2d_coupled.png"

# Quick suite (Release build only).
check: build
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)

# Each benchmark program once on its smallest sizes, so that they keep building and running
# (the numbers of docs/performance.md come from full runs, by hand).
bench-smoke: build
	cmake --build $(BUILD) --target bench_smoke

sanitize: deps
	cmake -S . -B $(BUILD_SAN) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPELTON_SANITIZE=ON
	cmake --build $(BUILD_SAN) -j $(JOBS)
	ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  ctest --test-dir $(BUILD_SAN) --output-on-failure -j $(JOBS) -LE slow

# Out-of-tree plugin: install Pelton, build the template against the installed package,
# run the framework's contract tests and a scene with it.
template: build
	.ci/template-check $(BUILD)

# libFuzzer over the scene parser and validator (clang build of its own, ~15 min first time).
fuzz: deps
	.ci/fuzz 60

test: check bench-smoke template sanitize fuzz

clean:
	rm -rf $(BUILD) $(BUILD_SAN) $(RESULTS)
