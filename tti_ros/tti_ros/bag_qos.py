"""offered_qos_profiles as rosbag2 writes and reads them (ros2/rosbag2, rosbag2_storage/qos.cpp).

A bag records, per topic, one profile per publisher that was recording-time visible. Version 9
metadata writes each profile as a YAML map with policy names ("reliable", "transient_local");
versions 4 to 8 wrote the list as one YAML string with the rmw enum numbers. Both are decoded
here, with rosbag2's own auto-detection (an integer history means the old form) and its
translation of the Foxy-era "infinite" durations. No rclpy: bag_info and bag_recover run
without ROS; record and play convert to and from rclpy QoSProfile through the policy names.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import yaml

#: libyaml's loader and dumper where PyYAML was built with it (ten times faster on a bag's metadata).
YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
YAML_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)

#: rmw's numbering of each policy (rmw/types.h), as versions 4 to 8 store them.
POLICY_NUMBERS = {
    "history": ("system_default", "keep_last", "keep_all", "unknown"),
    "reliability": ("system_default", "reliable", "best_effort", "unknown", "best_available"),
    "durability": ("system_default", "transient_local", "volatile", "unknown", "best_available"),
    "liveliness": ("system_default", "automatic", "manual_by_node", "manual_by_topic", "unknown",
                   "best_available"),
}
#: RMW_DURATION_INFINITE as rosbag2 writes it: (sec, nsec) of 2**63 - 1 ns.
INFINITE = (9223372036, 854775807)
#: What Foxy-era rmw implementations wrote for "infinite"; rosbag2 reads them as INFINITE.
_FOXY_INFINITE = {(0x7FFFFFFFFFFFFFFF // 10**9, 0x7FFFFFFFFFFFFFFF % 10**9),
                  (0x7FFFFFFF, 0xFFFFFFFF), (0x7FFFFFFF, 0x7FFFFFFF)}
#: rosbag2's default offer for a topic without recorded profiles (Rosbag2QoS: rmw_qos_profile_default).
DEFAULT_DEPTH = 10


class QosError(ValueError):
    """An offered_qos_profiles entry that cannot be decoded."""


@dataclass(frozen=True)
class Qos:
    """One publisher's offered QoS, policies by their rmw names, durations as (sec, nsec)."""

    history: str = "keep_last"
    depth: int = DEFAULT_DEPTH
    reliability: str = "reliable"
    durability: str = "volatile"
    deadline: tuple[int, int] = INFINITE
    lifespan: tuple[int, int] = INFINITE
    liveliness: str = "automatic"
    liveliness_lease_duration: tuple[int, int] = INFINITE
    avoid_ros_namespace_conventions: bool = False

    def to_yaml_map(self, version: int = 9) -> dict:
        """The map rosbag2 writes for this profile (policy names from version 9, numbers before)."""
        out = asdict(self)
        for policy, names in POLICY_NUMBERS.items():
            if version < 9:
                out[policy] = names.index(out[policy])
        for key in ("deadline", "lifespan", "liveliness_lease_duration"):
            out[key] = {"sec": out[key][0], "nsec": out[key][1]}
        return out


def qos_from_endpoint(profile) -> Qos:
    """A Qos from an rclpy QoSProfile (as get_publishers_info_by_topic reports each publisher)."""
    def duration(d):
        ns = d.nanoseconds
        return INFINITE if ns >= 2**63 - 1 else (ns // 10**9, ns % 10**9)
    return Qos(history=profile.history.name.lower(), depth=int(profile.depth),
               reliability=profile.reliability.name.lower(), durability=profile.durability.name.lower(),
               deadline=duration(profile.deadline), lifespan=duration(profile.lifespan),
               liveliness=profile.liveliness.name.lower(),
               liveliness_lease_duration=duration(profile.liveliness_lease_duration),
               avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions))


def _policy(node: dict, policy: str, numbered: bool) -> str:
    value = node.get(policy)
    names = POLICY_NUMBERS[policy]
    if numbered:
        if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value < len(names):
            raise QosError(f"{policy} = {value!r} is not an rmw {policy} number (0 to {len(names) - 1})")
        return names[value]
    if value not in names:
        raise QosError(f"{policy} = {value!r} is not one of {', '.join(names)}")
    return value


def _duration(node: dict, key: str) -> tuple[int, int]:
    value = node.get(key)
    if not isinstance(value, dict) or not all(isinstance(value.get(k), int) and value[k] >= 0 for k in ("sec", "nsec")):
        raise QosError(f"{key} = {value!r} is not a duration {{sec, nsec}} of non-negative integers")
    pair = (value["sec"], value["nsec"])
    return INFINITE if pair in _FOXY_INFINITE else pair


def _one_profile(node) -> Qos:
    if not isinstance(node, dict):
        raise QosError(f"a profile is {type(node).__name__}, not a map")
    history = node.get("history")
    numbered = isinstance(history, int) and not isinstance(history, bool)  # rosbag2's auto-detection
    depth = node.get("depth")
    if not isinstance(depth, int) or isinstance(depth, bool) or depth < 0:
        raise QosError(f"depth = {depth!r} is not a non-negative integer")
    avoid = node.get("avoid_ros_namespace_conventions")
    if not isinstance(avoid, bool):
        raise QosError(f"avoid_ros_namespace_conventions = {avoid!r} is not a bool")
    return Qos(history=_policy(node, "history", numbered), depth=depth,
               reliability=_policy(node, "reliability", numbered), durability=_policy(node, "durability", numbered),
               deadline=_duration(node, "deadline"), lifespan=_duration(node, "lifespan"),
               liveliness=_policy(node, "liveliness", numbered),
               liveliness_lease_duration=_duration(node, "liveliness_lease_duration"),
               avoid_ros_namespace_conventions=avoid)


def decode_profiles(value) -> list[Qos]:
    """Profiles from a metadata.yaml field or MCAP channel metadata: a YAML list (version 9), a
    YAML string holding one (versions 4 to 8, and every channel's metadata), or empty."""
    if value is None or value == "":
        return []
    if isinstance(value, str):
        try:
            value = yaml.load(value, Loader=YAML_LOADER)
        except yaml.YAMLError as err:
            raise QosError(f"not YAML ({type(err).__name__})") from None
        if value is None:
            return []
    if not isinstance(value, list):
        raise QosError(f"a {type(value).__name__}, not a list of profiles")
    return [_one_profile(item) for item in value]


def encode_profiles(profiles: list[Qos], version: int = 9) -> str:
    """The YAML string rosbag2 stores in channel metadata (and, before version 9, in metadata.yaml)."""
    if not profiles:
        return ""
    return yaml.dump([p.to_yaml_map(version) for p in profiles], Dumper=YAML_DUMPER, sort_keys=False)


def offer_for_replay(profiles: list[Qos], unknown_depth: int = DEFAULT_DEPTH) -> Qos:
    """What play offers: the recorded profile when every publisher offered the same compatibility
    policies (rosbag2's adapt_offer_to_recorded_offers), else rosbag2's default offer. The recorded
    depth is kept where it is known (keep_last with a depth: discovery reports history unknown and
    depth 0 for remote publishers, so a live recording rarely knows it); else unknown_depth."""
    if not profiles:
        return Qos(depth=unknown_depth)
    first = profiles[0]
    same = all((p.reliability, p.durability, p.deadline, p.liveliness, p.liveliness_lease_duration)
               == (first.reliability, first.durability, first.deadline, first.liveliness,
                   first.liveliness_lease_duration) for p in profiles)
    if not same:
        return Qos(depth=unknown_depth)
    depths = [p.depth for p in profiles if p.history == "keep_last" and p.depth > 0]
    if any(p.history == "keep_all" for p in profiles):
        history, depth = "keep_all", max(depths, default=unknown_depth)
    else:
        history, depth = "keep_last", max(depths, default=unknown_depth)
    return Qos(history=history, depth=depth, reliability=_known(first.reliability, "reliable"),
               durability=_known(first.durability, "volatile"), deadline=first.deadline, lifespan=first.lifespan,
               liveliness=_known(first.liveliness, "automatic"),
               liveliness_lease_duration=first.liveliness_lease_duration,
               avoid_ros_namespace_conventions=first.avoid_ros_namespace_conventions)


def _known(value: str, default: str) -> str:
    return default if value in ("unknown", "system_default", "best_available", "manual_by_node") else value
