# make setup   create/update .venv (ROS 2 Jazzy wheels, science stack, vistamp_msgs, this package editable)
# make test    setup, then the whole test suite      (PYTEST_ARGS="-m 'not slow'" to narrow it)
# make demo    setup, then the demo (vistamp-demo when installed, else the two-process service self-test)
VENV ?= .venv
PY := $(VENV)/bin/python
PYTEST_ARGS ?=
# pytest-xdist workers: the machine's two cores (many tests wait on DDS and subprocesses); 0 = in this process
TEST_WORKERS ?= 2

# ROS 2 stays on this machine: loopback discovery, logs inside the checkout. ROS_DOMAIN_ID is leased per run by
# test/conftest.py and vistamp-selftest; set it yourself to pin one.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export ROS_HOME ?= $(CURDIR)/.ros_home
export RMW_IMPLEMENTATION ?= rmw_fastrtps_cpp
# A guard variable leaked from another ROS-wheels venv would stop ours from setting its library path.
unexport _ROS_WHEELS_BOOTSTRAP_COMPLETE

.PHONY: setup test demo selftest

setup:
	@VENV="$(VENV)" bash scripts/setup.sh

test: setup
	$(PY) -m pytest -n $(TEST_WORKERS) $(PYTEST_ARGS)

demo: setup
	@if [ -x "$(VENV)/bin/vistamp-demo" ]; then "$(VENV)/bin/vistamp-demo"; \
	else echo "(vistamp-demo is not installed yet: running the two-process service self-test)"; "$(VENV)/bin/vistamp-selftest"; fi

selftest: setup
	"$(VENV)/bin/vistamp-selftest"
