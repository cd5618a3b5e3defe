#!/usr/bin/env python3
"""A Python client for trackplan: one plan on the shipped warehouse map.

Stubs are generated from ../../proto with grpcio-tools into a temporary directory, so the
only setup is `pip install -r examples/python/requirements.txt`. Start the server with
`cargo run --release -- serve`, then run `python3 examples/python/plan_client.py [HOST:PORT]`.
"""

import importlib
import os
import sys
import tempfile
import time

import grpc
from grpc_tools import protoc

HERE = os.path.dirname(os.path.abspath(__file__))
PROTO_ROOT = os.path.join(HERE, "..", "..", "proto")


def generated_stubs():
    """Compiles proto/trackplan/v1/*.proto and imports the planner stubs."""
    out = tempfile.mkdtemp(prefix="trackplan-stubs-")
    files = [
        os.path.join("trackplan", "v1", f)
        for f in ("types.proto", "planner.proto", "maps.proto")
    ]
    import grpc_tools

    well_known = os.path.join(os.path.dirname(grpc_tools.__file__), "_proto")
    code = protoc.main(
        ["protoc", f"-I{PROTO_ROOT}", f"-I{well_known}", f"--python_out={out}", f"--grpc_python_out={out}"]
        + files
    )
    if code != 0:
        sys.exit(f"protoc failed with status {code}")
    sys.path.insert(0, out)
    return (
        importlib.import_module("trackplan.v1.planner_pb2"),
        importlib.import_module("trackplan.v1.planner_pb2_grpc"),
        importlib.import_module("trackplan.v1.types_pb2"),
    )


def main():
    target = sys.argv[1] if len(sys.argv) > 1 else "127.0.0.1:50051"
    planner_pb2, planner_grpc, types_pb2 = generated_stubs()
    with grpc.insecure_channel(target) as channel:
        stub = planner_grpc.PlannerStub(channel)
        request = planner_pb2.PlanRequest(
            request_id="python-example",
            map_id="warehouse",
            start=types_pb2.Pose2D(x=2.0, y=3.0, yaw=1.5708),
            goal=types_pb2.Pose2D(x=20.0, y=16.0, yaw=0.0),
            mode=types_pb2.PLAN_MODE_TRACKED,
        )
        sent = time.perf_counter()
        try:
            response = stub.Plan(request, timeout=2.0)
        except grpc.RpcError as e:
            reason = dict(e.trailing_metadata() or ()).get("trackplan-reason", "")
            sys.exit(f"plan failed: {e.code().name} {reason}: {e.details()}")
        round_trip_ms = (time.perf_counter() - sent) * 1e3
        s = response.stats
        print(
            f"map {response.map_id} version {response.map_version}: {len(response.segments)} segments, "
            f"{s.length:.2f} m, planned in {s.planning_ms:.2f} ms, round trip {round_trip_ms:.2f} ms"
        )
        kinds = {v.number: v.name for v in planner_pb2.SegmentKind.DESCRIPTOR.values}
        for seg in response.segments:
            print(
                f"  {kinds[seg.kind]:<24} length {seg.length:6.3f} m  curvature {seg.curvature:+.3f} 1/m  "
                f"pivot {seg.pivot_angle:+.3f} rad  sprockets ({seg.sprockets.left:+.2f}, {seg.sprockets.right:+.2f}) rad/s"
            )
        # A malformed request: the reason is in the trailing metadata.
        try:
            stub.Plan(planner_pb2.PlanRequest(map_id="warehouse"), timeout=2.0)
        except grpc.RpcError as e:
            reason = dict(e.trailing_metadata() or ()).get("trackplan-reason", "")
            print(f"without start and goal: {e.code().name} ({reason}): {e.details()}")


if __name__ == "__main__":
    main()
