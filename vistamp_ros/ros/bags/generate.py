"""Generate synthetic rosbag2 bags of a ZED camera detecting a mug and a pen holder in the UR5 cell.

    vistamp-make-bag --out test/fixtures/bags/table_seed1 --seed 1 --duration 4 [--placement shelf_2]
                     [--scene ur5_cell] [--storage mcap|sqlite3] [--malformed] [--force]

Each bag holds (MCAP by default, rosbag2 version 9, no ROS installation needed: written with `rosbags`):

* ``/zed/zed_node/obj_det/objects`` (``zed_msgs/msg/ObjectsStamped``, the ZED wrapper's own type, zed_msgs 5.3.0)
  at 15 Hz: a mug (about 0.08 x 0.08 x 0.10 m) and a pen holder (about
  0.07 x 0.07 x 0.11 m) standing still on one target region of the scene (the table or a shelf board; one placement
  per bag), with gaussian noise (about 5 mm on the box centre, 2 mm per corner), confidences 40..99 (some below the
  default threshold of 50), a few SEARCHING frames, a lost pen holder track (SEARCHING, TERMINATE, absent, then a
  new track id), two frames whose mug box corners are zeros (exercises the position/dimensions fallback), and a few
  dropped camera frames;
* ``/joint_states`` (``sensor_msgs/msg/JointState``) at 30 Hz: the six UR joints at the scene's ``home`` start
  state with tiny noise;
* with ``--malformed`` also a topic of an unknown type (``acme_msgs/msg/Gizmo``) and one detection message whose
  bytes are corrupt (truncated CDR), for testing that tools skip them and go on.

The noise-free truth travels with the bag: ``ground_truth.yaml`` inside the bag directory (and the same content as
``custom_data['vistamp.ground_truth']`` of metadata.yaml): the objects' true boxes and their minimum enclosing
sphere, the target a perfect perception would report. Output is a deterministic function of the arguments.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer

from vistamp_ros.geometry.enclosing_sphere import minimum_enclosing_sphere
from vistamp_ros.ros.bags.types import make_typestore
from vistamp_ros.ros.perception import (
    TRACKING_OK,
    TRACKING_SEARCHING,
    TRACKING_TERMINATE,
    box_corners,
    zed_dimensions_to_half_extents,
)

OBJECTS_TOPIC = "/zed/zed_node/obj_det/objects"
OBJECTS_TYPE = "zed_msgs/msg/ObjectsStamped"
JOINT_TOPIC = "/joint_states"
JOINT_TYPE = "sensor_msgs/msg/JointState"
TF_STATIC_TOPIC = "/tf_static"
TF_TYPE = "tf2_msgs/msg/TFMessage"
UNKNOWN_TOPIC = "/vistamp/unknown_gizmo"
UNKNOWN_TYPE = "acme_msgs/msg/Gizmo"
UNKNOWN_MSGDEF = "uint32 id\nfloat64 value\n"
GROUND_TRUTH_FILE = "ground_truth.yaml"
GROUND_TRUTH_KEY = "vistamp.ground_truth"

UR_JOINTS = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)

# Nominal sizes as ZED reports them: dimensions_3d = (width, height, length) [m].
OBJECT_SPECS = {
    "mug": {"label_id": 0, "whl": (0.08, 0.10, 0.08)},
    "pen_holder": {"label_id": 1, "whl": (0.07, 0.11, 0.07)},
}

START_NS = 1_700_000_000 * 10**9  # fixed epoch of every generated bag (deterministic output)
DETECTION_RATE = 15.0
JOINT_RATE = 30.0
CENTER_SIGMA = 0.005
CORNER_SIGMA = 0.002
DIMENSION_SIGMA = 0.003

# A ZED 2i at HD720 looking at the objects (only used to fill plausible 2D boxes).
_FX = _FY = 700.0
_CX, _CY = 640.0, 360.0
_IMAGE_W, _IMAGE_H = 1280, 720


class GenerateError(RuntimeError):
    pass


@dataclass(frozen=True)
class PlacedObject:
    label: str
    label_id: int
    center: np.ndarray  # (3,) world
    whl: np.ndarray  # ZED (width, height, length)
    yaw: float
    corners: np.ndarray  # (8, 3) true corners


def _regions_of(scene, group: str):
    regs = [r for r in scene.target_regions.values() if r.group == group or r.name == group]
    return sorted(regs, key=lambda r: r.name)


def available_groups(scene) -> list[str]:
    return sorted({r.group or r.name for r in scene.target_regions.values()})


def place_objects(scene, group: str, rng: np.random.Generator) -> tuple[list[PlacedObject], object]:
    """Put the mug and the pen holder, standing upright, on one region of `group` (its lower face is the surface).

    Footprints stay inside the region and 2 cm apart; the objects are at most ~0.25 m apart (one compact target).
    """
    regions = _regions_of(scene, group)
    if not regions:
        raise GenerateError(
            f"scene {scene.name!r} has no target region of group {group!r} (groups: {available_groups(scene)})"
        )
    region = regions[int(rng.integers(len(regions)))]
    lo, hi = np.asarray(region.lo, float), np.asarray(region.hi, float)
    placed: list[PlacedObject] = []
    for label, spec in OBJECT_SPECS.items():
        whl = np.asarray(spec["whl"], float) + rng.uniform(-0.005, 0.005, 3)
        half = zed_dimensions_to_half_extents(whl)
        radius_xy = float(np.hypot(half[0], half[1]))
        xy_lo, xy_hi = lo[:2] + radius_xy, hi[:2] - radius_xy
        narrow = xy_hi < xy_lo  # region narrower than the object's footprint on that axis: centre it
        mid = 0.5 * (lo[:2] + hi[:2])
        xy_lo, xy_hi = np.where(narrow, mid, xy_lo), np.where(narrow, mid, xy_hi)
        for _attempt in range(2000):
            yaw = float(rng.uniform(-np.pi, np.pi))
            xy = rng.uniform(xy_lo, xy_hi)
            center = np.array([xy[0], xy[1], lo[2] + half[2]])
            ok = True
            for other in placed:
                d = float(np.linalg.norm(center[:2] - other.center[:2]))
                r_other = float(np.hypot(*zed_dimensions_to_half_extents(other.whl)[:2]))
                if d < radius_xy + r_other + 0.02 or d > 0.25:
                    ok = False
            if ok:
                break
        else:
            raise GenerateError(f"cannot place {label} on region {region.name!r} of scene {scene.name!r}")
        placed.append(
            PlacedObject(label, int(spec["label_id"]), center, whl, yaw, box_corners(center, half, yaw))
        )
    return placed, region


def _home_arm_q(scene) -> np.ndarray:
    if "home" not in scene.start_states:
        raise GenerateError(f"scene {scene.name!r} has no 'home' start state (has {sorted(scene.start_states)})")
    q = np.asarray(scene.start_states["home"].q, float).reshape(-1)
    if q.size == 6:
        return q
    if q.size == 9:  # mobile base first: base_x, base_y, base_yaw, then the arm
        return q[3:]
    raise GenerateError(f"home start state of {scene.name!r} has {q.size} joints, expected 6 or 9")


def _stamp(store, ns: int):
    Time = store.types["builtin_interfaces/msg/Time"]
    return Time(sec=int(ns // 10**9), nanosec=int(ns % 10**9))


def _header(store, ns: int, frame_id: str):
    return store.types["std_msgs/msg/Header"](stamp=_stamp(store, ns), frame_id=frame_id)


def _look_at_camera(target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Camera position and world->optical rotation for a camera 1.2 m in front of and 0.5 m above `target`."""
    cam = target + np.array([-1.2, 0.0, 0.5])
    z = target - cam
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return cam, np.stack([x, y, z])  # rows: optical axes in world


def _project_box(corners: np.ndarray, cam: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """(4, 2) uint32 pixel corners (tl, tr, br, bl) of the projected box, clipped to the image."""
    pc = (corners - cam) @ rot.T
    z = np.maximum(pc[:, 2], 1e-3)
    u = _FX * pc[:, 0] / z + _CX
    v = _FY * pc[:, 1] / z + _CY
    u0, u1 = np.clip([u.min(), u.max()], 0, _IMAGE_W - 1)
    v0, v1 = np.clip([v.min(), v.max()], 0, _IMAGE_H - 1)
    return np.array([[u0, v0], [u1, v0], [u1, v1], [u0, v1]]).round().astype(np.uint32)


def camera_pose(cam: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """world <- camera transform of a ZED ``*_left_camera_frame`` (ROS body axes: x forward, y left, z up) at
    ``cam`` looking along the optical z of ``rot`` (rows: optical axes in world)."""
    pose = np.eye(4)
    pose[:3, :3] = np.stack([rot[2], -rot[0], -rot[1]], axis=1)
    pose[:3, 3] = cam
    return pose


def _object_msg(store, obj: PlacedObject, *, label_id, confidence, state, rng, cam, rot, zero_corners=False,
                to_camera=None):
    T = store.types
    f32 = np.float32
    sigma = CENTER_SIGMA * (2.0 if state != TRACKING_OK else 1.0)
    offset = rng.normal(0.0, sigma, 3)
    corners = obj.corners + offset + rng.normal(0.0, CORNER_SIGMA, (8, 3))
    position = obj.center + offset
    dims = obj.whl + rng.normal(0.0, DIMENSION_SIGMA, 3)
    velocity = rng.normal(0.0, 0.002, 3)
    pix = _project_box(obj.corners, cam, rot)
    if to_camera is not None:  # what a camera-frame detector reports (the draws above are the same either way)
        corners = corners @ to_camera[:3, :3].T + to_camera[:3, 3]
        position = to_camera[:3, :3] @ position + to_camera[:3, 3]
        velocity = to_camera[:3, :3] @ velocity
    if zero_corners:
        corners = np.zeros((8, 3))
    kp3 = T["zed_msgs/msg/Keypoint3D"]
    kp2f = T["zed_msgs/msg/Keypoint2Df"]
    kp2i = T["zed_msgs/msg/Keypoint2Di"]
    zero3 = lambda: kp3(kp=np.zeros(3, f32))  # noqa: E731
    return T["zed_msgs/msg/Object"](
        label=obj.label,
        label_id=int(label_id),
        sublabel="",
        confidence=f32(confidence),
        position=position.astype(f32),
        position_covariance=np.array([sigma**2, 0, 0, sigma**2, 0, sigma**2], f32),
        velocity=velocity.astype(f32),
        tracking_available=True,
        tracking_state=int(state),
        action_state=0,
        bounding_box_2d=T["zed_msgs/msg/BoundingBox2Di"](corners=[kp2i(kp=p) for p in pix]),
        bounding_box_3d=T["zed_msgs/msg/BoundingBox3D"](corners=[kp3(kp=c.astype(f32)) for c in corners]),
        dimensions_3d=dims.astype(f32),
        skeleton_available=False,
        body_format=0,
        head_bounding_box_2d=T["zed_msgs/msg/BoundingBox2Df"](
            corners=[kp2f(kp=np.zeros(2, f32)) for _ in range(4)]
        ),
        head_bounding_box_3d=T["zed_msgs/msg/BoundingBox3D"](corners=[zero3() for _ in range(8)]),
        head_position=np.zeros(3, f32),
        skeleton_2d=T["zed_msgs/msg/Skeleton2D"](keypoints=[kp2f(kp=np.zeros(2, f32)) for _ in range(70)]),
        skeleton_3d=T["zed_msgs/msg/Skeleton3D"](keypoints=[zero3() for _ in range(70)]),
    )


def _timeline(n_frames: int, rng: np.random.Generator) -> dict:
    """Which frames are dropped, and the per-frame state of each object track."""
    dropped = set(rng.choice(np.arange(1, n_frames), size=min(3, max(n_frames - 1, 0)), replace=False).tolist())
    # mug: OK, a SEARCHING stretch of 4 frames, two frames without box corners.
    s0 = int(rng.integers(n_frames // 5, max(n_frames // 5 + 1, n_frames - 5)))
    mug_state = {k: TRACKING_OK for k in range(n_frames)}
    for k in range(s0, min(s0 + 4, n_frames)):
        mug_state[k] = TRACKING_SEARCHING
    kept = np.array([k for k in range(1, n_frames) if k not in dropped], dtype=int)
    zero_frames = set(rng.choice(kept, size=min(2, kept.size), replace=False).tolist()) if kept.size else set()
    # pen holder: SEARCHING x3, TERMINATE, absent x8, then a new track.
    p0 = int(rng.integers(max(1, int(0.3 * n_frames)), max(2, int(0.5 * n_frames))))
    pen_state: dict[int, int | None] = {}
    for k in range(n_frames):
        if k < p0:
            pen_state[k] = TRACKING_OK
        elif k < p0 + 3:
            pen_state[k] = TRACKING_SEARCHING
        elif k == p0 + 3:
            pen_state[k] = TRACKING_TERMINATE
        elif k < p0 + 12:
            pen_state[k] = None
        else:
            pen_state[k] = TRACKING_OK
    return {"dropped": dropped, "mug": mug_state, "pen": pen_state, "zero": zero_frames, "pen_reappear": p0 + 12}


def _confidence(rng: np.random.Generator, state: int) -> float:
    if rng.random() < 0.1:
        return float(rng.uniform(40.0, 50.0))  # below the default threshold
    lo = 40.0 if state != TRACKING_OK else 55.0
    return float(rng.uniform(lo, 99.0))


def ground_truth_dict(scene, group, region, placed, sphere, frame_id, seed, duration, home_q) -> dict:
    return {
        "scene": scene.name,
        "seed": int(seed),
        "duration": float(duration),
        "placement": group,
        "region": region.name,
        "frame_id": frame_id,
        "objects_topic": OBJECTS_TOPIC,
        "joint_states_topic": JOINT_TOPIC,
        "objects": [
            {
                "label": o.label,
                "center": [float(x) for x in o.center],
                "dimensions_whl": [float(x) for x in o.whl],
                "yaw": float(o.yaw),
                "corners": [[float(x) for x in c] for c in o.corners],
            }
            for o in placed
        ],
        "target_sphere": {"center": [float(x) for x in sphere.center], "radius": float(sphere.radius)},
        "start_state": {"name": "home", "joint_names": list(UR_JOINTS), "position": [float(x) for x in home_q]},
    }


def generate_bag(
    out: str | Path,
    *,
    seed: int = 0,
    duration: float = 4.0,
    scene: str = "ur5_cell",
    placement: str | None = None,
    storage: str = "mcap",
    frame_id: str = "world",
    malformed: bool = False,
    force: bool = False,
    camera_frame: str = "",
) -> dict:
    """Write one bag to the directory `out` (must not exist unless `force`); returns the ground-truth dict.

    ``camera_frame`` (e.g. zed_left_camera_frame): the detections are in that frame, as the ZED wrapper publishes
    them, and the bag carries the camera's extrinsic (``frame_id`` <- camera) on /tf_static; the random draws, and so
    the objects in ``frame_id``, are those of the same seed without it."""
    from vistamp_ros.scene.loader import load_scene

    out = Path(out)
    if not duration > 0 or not np.isfinite(duration):
        raise GenerateError(f"duration must be positive, got {duration}")
    if out.exists():
        if not force:
            raise GenerateError(f"{out} exists (use --force to overwrite)")
        if not (out / "metadata.yaml").exists():
            raise GenerateError(f"refusing to delete {out}: it exists and is not a bag directory")
        shutil.rmtree(out)
    scene_obj = load_scene(scene)
    rng = np.random.default_rng(seed)
    groups = available_groups(scene_obj)
    if placement in (None, "", "random"):
        if not groups:
            raise GenerateError(f"scene {scene_obj.name!r} has no target regions")
        placement = groups[int(rng.integers(len(groups)))]
    placed, region = place_objects(scene_obj, placement, rng)
    sphere = minimum_enclosing_sphere(np.concatenate([o.corners for o in placed]))
    home_q = _home_arm_q(scene_obj)
    cam, rot = _look_at_camera(sphere.center)
    extrinsic = camera_pose(cam, rot) if camera_frame else None
    to_camera = np.linalg.inv(extrinsic) if camera_frame else None

    store = make_typestore()
    T = store.types
    n_det = max(1, int(round(duration * DETECTION_RATE)))
    n_js = max(1, int(round(duration * JOINT_RATE)))
    timeline = _timeline(n_det, rng)
    corrupt_frame = None
    if malformed:  # own random stream: the good messages equal those of the same bag without --malformed
        published = [k for k in range(n_det) if k not in timeline["dropped"]]
        corrupt_frame = published[int(np.random.default_rng([seed, 1]).integers(len(published)))]

    records: list[tuple[int, int, str, bytes]] = []  # (bag time, order, topic, data)
    corrupt_ns = None
    pen_id = OBJECT_SPECS["pen_holder"]["label_id"]
    for k in range(n_det):
        capture_ns = START_NS + int(round(k * 1e9 / DETECTION_RATE))
        latency_ns = int(rng.uniform(30e6, 60e6))
        objs = []
        for obj in placed:
            if obj.label == "mug":
                state = timeline["mug"][k]
                lid = obj.label_id
            else:
                state = timeline["pen"][k]
                lid = pen_id + (10 if k >= timeline["pen_reappear"] else 0)
            if state is None:
                continue
            objs.append(
                _object_msg(
                    store,
                    obj,
                    label_id=lid,
                    confidence=_confidence(rng, state),
                    state=state,
                    rng=rng,
                    cam=cam,
                    rot=rot,
                    zero_corners=(obj.label == "mug" and k in timeline["zero"]),
                    to_camera=to_camera,
                )
            )
        if k in timeline["dropped"]:
            continue  # the frame was computed (same random stream) but never published
        msg = T[OBJECTS_TYPE](header=_header(store, capture_ns, camera_frame or frame_id), objects=objs)
        data = bytes(store.serialize_cdr(msg, OBJECTS_TYPE))
        if k == corrupt_frame:
            data = data[: len(data) // 2]  # truncated: deserialisation must fail
            corrupt_ns = capture_ns + latency_ns
        records.append((capture_ns + latency_ns, 0, OBJECTS_TOPIC, data))

    for k in range(n_js):
        t_ns = START_NS + int(round(k * 1e9 / JOINT_RATE))
        msg = T[JOINT_TYPE](
            header=_header(store, t_ns, ""),
            name=list(UR_JOINTS),
            position=home_q + rng.normal(0.0, 2e-5, 6),
            velocity=rng.normal(0.0, 1e-4, 6),
            effort=rng.normal(0.0, 0.02, 6),
        )
        records.append((t_ns + 1_000_000, 1, JOINT_TOPIC, bytes(store.serialize_cdr(msg, JOINT_TYPE))))

    if malformed:
        # CDR of "uint32 id, float64 value", little endian, for a type nobody can import.
        for k in range(5):
            data = b"\x00\x01\x00\x00" + int(k).to_bytes(4, "little") + np.float64(k * 0.5).tobytes()
            records.append((START_NS + k * 500_000_000 + 7_000_000, 2, UNKNOWN_TOPIC, data))

    if camera_frame:
        from vistamp_ros.ros.conversions import matrix_to_transform

        tf = matrix_to_transform(extrinsic)
        Vec, Quat = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
        stamped = T["geometry_msgs/msg/TransformStamped"](
            header=_header(store, START_NS, frame_id), child_frame_id=camera_frame,
            transform=T["geometry_msgs/msg/Transform"](
                translation=Vec(x=tf.translation.x, y=tf.translation.y, z=tf.translation.z),
                rotation=Quat(x=tf.rotation.x, y=tf.rotation.y, z=tf.rotation.z, w=tf.rotation.w)))
        data = bytes(store.serialize_cdr(T[TF_TYPE](transforms=[stamped]), TF_TYPE))
        records.append((START_NS - 1_000_000, -1, TF_STATIC_TOPIC, data))
    records.sort(key=lambda r: (r[0], r[1]))
    gt = ground_truth_dict(scene_obj, placement, region, placed, sphere, frame_id, seed, duration, home_q)
    if camera_frame:
        gt["camera"] = {"frame_id": camera_frame, "extrinsic": extrinsic.round(12).tolist()}
    if malformed:
        gt["malformed"] = {
            "unknown_topic": UNKNOWN_TOPIC,
            "unknown_type": UNKNOWN_TYPE,
            "corrupt_topic": OBJECTS_TOPIC,
            "corrupt_timestamp_ns": corrupt_ns,
        }

    plugin = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}.get(storage)
    if plugin is None:
        raise GenerateError(f"unknown storage {storage!r} (mcap or sqlite3)")
    writer = Writer(out, version=9, storage_plugin=plugin)
    summary = {k: gt[k] for k in ("scene", "seed", "placement", "region", "frame_id", "target_sphere")}
    writer.set_custom_data(GROUND_TRUTH_KEY, json.dumps(summary, sort_keys=True))
    with writer:
        qos = [_offered_qos()]
        conns = {
            OBJECTS_TOPIC: writer.add_connection(OBJECTS_TOPIC, OBJECTS_TYPE, typestore=store, offered_qos_profiles=qos),
            JOINT_TOPIC: writer.add_connection(JOINT_TOPIC, JOINT_TYPE, typestore=store, offered_qos_profiles=qos),
        }
        if camera_frame:
            conns[TF_STATIC_TOPIC] = writer.add_connection(TF_STATIC_TOPIC, TF_TYPE, typestore=store,
                                                           offered_qos_profiles=[_latched_qos()])
        if malformed:
            conns[UNKNOWN_TOPIC] = writer.add_connection(
                UNKNOWN_TOPIC, UNKNOWN_TYPE, msgdef=UNKNOWN_MSGDEF, rihs01="RIHS01_" + "0" * 64
            )
        for t_ns, _order, topic, data in records:
            writer.write(conns[topic], t_ns, data)
    (out / GROUND_TRUTH_FILE).write_text(yaml.safe_dump(gt, sort_keys=False))
    return gt


def _offered_qos(durability=QosDurability.VOLATILE, depth: int = 10) -> Qos:
    """What the ZED wrapper and the UR driver offer (rclcpp defaults): reliable, volatile, keep last 10."""
    inf = QosTime(2147483647, 4294967295)
    return Qos(
        history=QosHistory.KEEP_LAST,
        depth=depth,
        reliability=QosReliability.RELIABLE,
        durability=durability,
        deadline=inf,
        lifespan=inf,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=inf,
        avoid_ros_namespace_conventions=False,
    )


def _latched_qos() -> Qos:
    """What a static_transform_publisher offers on /tf_static: reliable, transient local, keep last 1."""
    return _offered_qos(QosDurability.TRANSIENT_LOCAL, depth=1)


def load_ground_truth(bag_dir: str | Path) -> dict:
    """The ground truth of a generated bag: ground_truth.yaml, else the summary in metadata.yaml's custom_data
    (scene, seed, placement, region, frame_id, target_sphere)."""
    bag_dir = Path(bag_dir)
    path = bag_dir / GROUND_TRUTH_FILE
    if path.is_file():
        return yaml.safe_load(path.read_text())
    meta = yaml.safe_load((bag_dir / "metadata.yaml").read_text())
    custom = meta["rosbag2_bagfile_information"].get("custom_data") or {}
    if GROUND_TRUTH_KEY not in custom:
        raise GenerateError(f"{bag_dir} has no {GROUND_TRUTH_FILE} and no custom_data[{GROUND_TRUTH_KEY!r}]")
    return json.loads(custom[GROUND_TRUTH_KEY])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="vistamp-make-bag", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, help="bag directory to create")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=4.0, help="seconds of data (default 4)")
    parser.add_argument("--scene", default="ur5_cell")
    parser.add_argument("--placement", default="random", help="target region group: table, shelf_1, ... or random")
    parser.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    parser.add_argument("--frame-id", default="world", help="header.frame_id of the detections (planning frame)")
    parser.add_argument("--malformed", action="store_true", help="add an unknown-type topic and a corrupt message")
    parser.add_argument("--camera-frame", default="", help="detections in this camera frame (e.g. "
                        "zed_left_camera_frame), its extrinsic on /tf_static")
    parser.add_argument("--force", action="store_true", help="replace an existing bag directory")
    args = parser.parse_args(argv)
    try:
        gt = generate_bag(
            args.out,
            seed=args.seed,
            duration=args.duration,
            scene=args.scene,
            placement=args.placement,
            storage=args.storage,
            frame_id=args.frame_id,
            malformed=args.malformed,
            force=args.force,
            camera_frame=args.camera_frame,
        )
    except Exception as exc:  # noqa: BLE001 - CLI: one clear line, non-zero exit
        print(f"vistamp-make-bag: error: {exc}", file=sys.stderr)
        return 1
    ts = gt["target_sphere"]
    print(
        f"wrote {args.out}: {gt['placement']} ({gt['region']}), target centre "
        f"{np.round(ts['center'], 4).tolist()} radius {ts['radius']:.4f} m"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
