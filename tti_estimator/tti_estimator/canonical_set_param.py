"""The canonical set of the nodes that match ring bins against it (param_match's preset methods,
curve_fit/hybrid's seed): its parameter, and its load at start-up, built first if missing or
stale (35 to 90 s, which a stop signal ends at once: the node exits 0)."""
from __future__ import annotations

from tti_core.estimators.param_match.canonical_set import CanonicalSet, check_set_path, load_canonical_set
from tti_ros.node_main import interruptible
from tti_ros.parameters import Param


def canonical_set_param(methods: str) -> Param:
    """The canonical_set_path parameter of a node whose `methods` (e.g. 'hybrid') use the set."""
    return Param("canonical_set_path", "", f"{methods}: canonical set file (empty: $TTI_CACHE_DIR or "
                 "~/.cache/tti_core); built there if missing or stale (a file that is not a set, a directory or a "
                 "missing directory is refused)", check=lambda v: check_set_path("canonical_set_path", v))


def load_node_set(node, path: str) -> CanonicalSet:
    """The set at path ('' for the default), built first if need be; logged on node."""
    with interruptible():  # a build takes 35 to 90 s: Ctrl-C ends it at once
        cset = load_canonical_set(path or None)
    node.get_logger().info(f"canonical set {cset.n_entries} entries (physics {cset.physics_hash})")
    return cset
