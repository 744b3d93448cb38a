"""Test session set-up: DDS on loopback only, and a ROS_DOMAIN_ID of this run's own.

Every ROS test process (this one and the nodes it starts) inherits both, so two test runs
on one machine never see each other's messages (ROS_WHEELS.md: parallel runs on one domain
cross-talk). The domain id stays reserved (domain_coordinator holds a port) until the
session ends. Pure tti_core tests run without ROS installed.
"""
import os
import random
import sys

import pytest

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

_reservation = None


def pytest_configure(config):
    global _reservation
    try:
        import domain_coordinator
    except ImportError:  # tti_core alone, without the ROS wheels
        return
    # start the search at a random id: a stray process of an earlier run, if any, sits on a
    # low id, and the next run must not join it
    start = random.SystemRandom().randrange(100)
    ids = iter((start + i) % 100 + 1 for i in range(100))
    _reservation = domain_coordinator.domain_id(selector=lambda: next(ids))
    os.environ["ROS_DOMAIN_ID"] = str(_reservation.__enter__())


@pytest.fixture(autouse=True)
def _no_stray_processes():
    """Whatever a test spawned is stopped when it ends, pass or fail."""
    yield
    rostools = sys.modules.get("rostools")
    if rostools is not None:
        rostools.reap_spawned()


def pytest_unconfigure(config):
    if _reservation is not None:
        _reservation.__exit__(None, None, None)
