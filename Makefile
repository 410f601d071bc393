# Entry points for costmap_2d_py: install system deps, build the catkin
# workspace, run unit tests and rostests, run the demo and the benchmarks.
# Everything runs with Debian's /usr/bin/python3, the one that has ROS.

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := test
# The steps of `make test` must run in order (deps before build before tests).
.NOTPARALLEL:

PY := /usr/bin/python3
WS := $(CURDIR)/build/ws
DEVEL_SETUP := $(WS)/devel/setup.bash
PKG_LINK := $(WS)/src/costmap_2d_py
# What `make unit` collects (override to run one file: make unit UNIT_TESTS=test/unit/test_x.py).
UNIT_TESTS := test/unit
IN_DEVEL := source $(DEVEL_SETUP) &&

# Numba's on-disk cache lives in the build space, not beside the sources.
export NUMBA_CACHE_DIR := $(CURDIR)/build/numba_cache
# ROS logs and rostest results go to the build space too, not to ~/.ros.
export ROS_HOME := $(CURDIR)/build/ros_home
# Every ROS node we start (rostest's own master included) binds to loopback.
export ROS_HOSTNAME := 127.0.0.1
export PYTHONDONTWRITEBYTECODE := 1

# Debian 12 packages the build, the tests and the demo need. The ros-*-msgs
# packages carry the .msg files that genmsg, rosmsg and rostopic read; the
# python3-*-msgs packages carry only the generated Python. tf2-tools has
# tf2_ros' static_transform_publisher; rosbash has rosrun; librostest-dev has
# rostest's CMake config (add_rostest);
# libdynamic-reconfigure-config-init-mutex-dev has the dynamic_reconfigure
# CMake macros (generate_dynamic_reconfigure_options).
APT_PACKAGES := \
	catkin cmake g++ make python3-catkin-pkg python3-setuptools \
	ros-message-generation ros-message-runtime python3-genpy \
	python3-rospy python3-rosmaster python3-roslaunch rosout \
	python3-rostest librostest-dev \
	python3-rosnode python3-rostopic python3-rosparam python3-rosmsg python3-rosservice \
	python3-rospkg rospack-tools rosbash python3-rosbag \
	python3-tf2 python3-tf2-ros tf2-tools \
	python3-std-msgs ros-std-msgs python3-std-srvs ros-std-srvs \
	python3-geometry-msgs ros-geometry-msgs \
	python3-sensor-msgs ros-sensor-msgs \
	python3-nav-msgs ros-nav-msgs \
	python3-map-msgs ros-map-msgs \
	python3-dynamic-reconfigure libdynamic-reconfigure-config-init-mutex-dev \
	python3-numpy python3-numba python3-yaml python3-pil python3-tqdm \
	python3-visualization-msgs ros-visualization-msgs \
	python3-dask python3-distributed python3-matplotlib \
	python3-diagnostic-updater python3-diagnostic-msgs ros-diagnostic-msgs \
	python3-pytest

.PHONY: deps build unit rostest run-unit run-rostest test demo bench soak clean

# Silent and quick when everything is there: one dpkg-query for all packages.
deps:
	@installed=$$(dpkg-query -W -f='$${Package} $${Status}\n' $(APT_PACKAGES) 2>/dev/null \
	    | awk '$$NF == "installed" {print $$1}' || true); \
	missing=""; \
	for p in $(APT_PACKAGES); do \
	  grep -qx "$$p" <<< "$$installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "make deps: installing$$missing"; \
	  sudo=""; [ "$$(id -u)" -eq 0 ] || sudo=sudo; \
	  $$sudo apt-get update -qq; \
	  DEBIAN_FRONTEND=noninteractive $$sudo apt-get install -y -q --no-install-recommends $$missing; \
	fi

# A catkin workspace in build/ws whose only package is this repository.
# build/ws/src/costmap_2d_py is a directory of symlinks to the repository's
# top-level entries, all but build/: a single symlink to the repository root
# would contain build/ws/src/costmap_2d_py itself, and the ROS tools that walk
# a package following symlinks (roslaunch and rostest resolving pkg/type,
# rosrun's find -L) would loop through it or find every file many times over.
build: deps
	@mkdir -p $(WS)/src $(NUMBA_CACHE_DIR) $(ROS_HOME)
	@if [ -L $(PKG_LINK) ]; then rm $(PKG_LINK); fi
	@mkdir -p $(PKG_LINK)
	@find $(PKG_LINK) -mindepth 1 -maxdepth 1 -type l -delete
	@for entry in $(CURDIR)/*; do \
	  [ "$$(basename "$$entry")" = build ] || ln -sfn "$$entry" $(PKG_LINK)/; \
	done
	@echo "make build: catkin_make in $(WS) (log: build/catkin_make.log)"
	@cd $(WS) && if ! catkin_make -DPYTHON_EXECUTABLE=$(PY) -DCATKIN_ENABLE_TESTING=ON \
	      > $(CURDIR)/build/catkin_make.log 2>&1; then \
	  tail -n 60 $(CURDIR)/build/catkin_make.log; \
	  echo "make build: catkin_make FAILED (full log: build/catkin_make.log)"; exit 1; \
	fi
	@echo "make build: ok ($(DEVEL_SETUP))"

# `unit` and `rostest` build first; `test` builds once and then runs both
# tiers even when the first fails, so one run reports every failure.
unit: build
	@$(MAKE) --no-print-directory run-unit
rostest: build
	@$(MAKE) --no-print-directory run-rostest

# pytest exits 5 when it collects no test: that is not a failure of the
# package, so it is reported and passed over.
run-unit:
	@mkdir -p $(CURDIR)/build
	@rc=0; bash -c '$(IN_DEVEL) cd $(CURDIR) && $(PY) -m pytest $(UNIT_TESTS) -q -rs' \
	  2>&1 | tee $(CURDIR)/build/unit.log || rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "make unit: no unit tests collected"; rc=0; fi; \
	exit $$rc

# Each rostest starts its own master on a free port (rostest's default: it
# never touches a master on 11311). The closing line counts test cases, read
# from rostest's own summary (TESTS, ERRORS, FAILURES); a .test file whose test
# node never ran counts as one failure.
run-rostest:
	@mkdir -p $(CURDIR)/build
	@bash -c '$(IN_DEVEL) cd $(CURDIR) && \
	  files=0; bad_files=""; passed=0; failed=0; out=$$(mktemp); \
	  summary() { sed -e "s/\x1b\[[0-9;]*m//g" "$$out" \
	    | sed -n "s/^ \* $$1: \([0-9]*\).*/\1/p" | tail -n 1; }; \
	  for f in test/integration/*.test; do \
	    [ -e "$$f" ] || continue; files=$$((files+1)); name=$$(basename "$$f"); \
	    echo "=== rostest costmap_2d_py $$name"; \
	    rostest costmap_2d_py "$$name" 2>&1 | tee "$$out"; rc=$${PIPESTATUS[0]}; \
	    tests=$$(summary TESTS); errors=$$(summary ERRORS); failures=$$(summary FAILURES); \
	    bad=$$(( $${errors:-0} + $${failures:-0} )); \
	    if [ $$rc -ne 0 ]; then bad_files="$$bad_files $$name"; [ $$bad -gt 0 ] || bad=1; fi; \
	    ok=$$(( $${tests:-0} - bad )); [ $$ok -ge 0 ] || ok=0; passed=$$(( passed + ok )); \
	    failed=$$(( failed + bad )); \
	  done; rm -f "$$out"; \
	  echo "rostest: $$files .test file(s)$${bad_files:+, failed:$$bad_files}"; \
	  echo "rostest: $$passed passed, $$failed failed"; \
	  [ -z "$$bad_files" ]' 2>&1 | tee $(CURDIR)/build/rostest.log

# The last line adds up both tiers: pytest's closing line and rostest's.
test: deps build
	@unit_rc=0; rostest_rc=0; \
	$(MAKE) --no-print-directory run-unit || unit_rc=$$?; \
	$(MAKE) --no-print-directory run-rostest || rostest_rc=$$?; \
	count() { { grep -oE "[0-9]+ $$2" <<< "$$1" || true; } | awk "{n += \$$1} END {print n + 0}"; }; \
	unit_line=$$(grep -E "^=*.*[0-9]+ (passed|failed|error|errors)|no tests ran" build/unit.log | tail -n 1 || true); \
	rostest_line=$$(grep -E "^rostest: [0-9]+ passed" build/rostest.log | tail -n 1 || true); \
	passed=$$(( $$(count "$$unit_line" passed) + $$(count "$$rostest_line" passed) )); \
	failed=$$(( $$(count "$$unit_line" failed) + $$(count "$$unit_line" errors\?) + $$(count "$$rostest_line" failed) )); \
	skipped=$$(count "$$unit_line" skipped); \
	[ $$unit_rc -eq 0 ] && [ $$rostest_rc -eq 0 ] || [ $$failed -gt 0 ] || failed=1; \
	echo "make test: unit $$([ $$unit_rc -eq 0 ] && echo ok || echo FAILED), rostest $$([ $$rostest_rc -eq 0 ] && echo ok || echo FAILED)"; \
	echo "total: $$passed passed, $$failed failed$$([ $$skipped -eq 0 ] || echo ", $$skipped skipped")"; \
	[ $$unit_rc -eq 0 ] && [ $$rostest_rc -eq 0 ]

# `make demo [DEMO_SECONDS=20] [RVIZ=1]`: see scripts/run_demo (sim/demo.py).
DEMO_SECONDS ?= 20
RVIZ ?= 0
demo: build
	@bash -c '$(IN_DEVEL) cd $(CURDIR) && DEMO_SECONDS=$(DEMO_SECONDS) RVIZ=$(RVIZ) scripts/run_demo'

# Benchmarks print figures; they are not tests. One table on stdout, also
# written to build/bench/results.md (each suite's log: build/bench/<suite>.log).
# BENCH_ARGS is passed on, e.g. make bench BENCH_ARGS=--quick.
bench: build
	@bash -c '$(IN_DEVEL) cd $(CURDIR) && $(PY) bench/run_all.py $(BENCH_ARGS)'

# The soak run (bench/soak.py): SOAK_SECONDS of the node under a 40 Hz laser
# and a 15 Hz 50 000-point cloud; prints rates, CPU per cycle and RSS.
SOAK_SECONDS ?= 600
soak: build
	@bash -c '$(IN_DEVEL) cd $(CURDIR) && $(PY) bench/soak.py --seconds $(SOAK_SECONDS)'

clean:
	rm -rf build
