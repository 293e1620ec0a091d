# CAVES: `make setup` installs everything (Debian packages, .venv, catkin build); `make test` runs
# every test; see README.md. Each target is idempotent and fast when there is nothing to do.
SHELL := /bin/bash
.DEFAULT_GOAL := help
VENV_STAMP := .venv/.installed-requirements

.PHONY: help setup apt venv build install test lint compat demo bench clean

help:
	@echo "make setup   install Debian packages, .venv and build the workspace"
	@echo "make demo    setup, then the paper's experiments in simulation, VET against the baseline"
	@echo "make test    setup, then make lint, pytest, compat, gtest, rostest and the simulated runs"
	@echo "make lint    catkin_lint, ruff, mypy and cppcheck, all clean"
	@echo "make compat  the robots' pure packages' unit tests under Python 3.8 (ROS Noetic's numpy 1.17)"
	@echo "make bench   benchmarks (detector, simulation, PX4 bridge): printed, saved in out/bench/"
	@echo "make install setup, then the install space in install/ (source install/setup.bash)"
	@echo "make clean   remove build/, devel/, install/ and .venv/"

setup: apt venv build

apt:
	@scripts/setup_apt.sh

venv: apt $(VENV_STAMP)

$(VENV_STAMP): requirements.txt
	/usr/bin/python3 -m venv --system-site-packages .venv
	.venv/bin/pip install --quiet --disable-pip-version-check -r requirements.txt
	touch .venv/CATKIN_IGNORE
	cp requirements.txt $@

build: venv
	@scripts/build.sh

# catkin_make install's equivalent: every package's install rules into install/ (the prefix
# scripts/build.sh configures); DESTDIR=DIR puts it under DIR instead
# (install/CATKIN_IGNORE: catkin and rospack must not take its share/ for source packages)
install: build
	@mkdir -p install && touch install/CATKIN_IGNORE
	@cmake --build build --target install > build/install.log 2>&1 \
	  || { tail -30 build/install.log; exit 1; }
	@echo "install: ok ($${DESTDIR}$(CURDIR)/install; source its setup.bash)"

lint: setup
	@scripts/run_tests.sh lint

test: setup
	@scripts/run_tests.sh all

compat:
	@scripts/compat.sh

demo: setup
	@source scripts/ros_env.sh && python -m caves_experiments.demo --out out/demo

bench: setup
	@scripts/bench.sh

clean:
	rm -rf build devel install .venv .venv-noetic
