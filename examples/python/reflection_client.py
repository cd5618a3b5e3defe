#!/usr/bin/env python3
"""Plans through gRPC reflection alone: no .proto files, no generated stubs.

The server describes its services (grpc.reflection.v1alpha); this script builds the
messages from those descriptors and calls trackplan.v1.Planner/Plan dynamically, as grpcurl
does. `python3 examples/python/reflection_client.py [HOST:PORT]`.
"""

import sys

import grpc
from google.protobuf import descriptor_pool, json_format, message_factory
from grpc_reflection.v1alpha.proto_reflection_descriptor_database import (
    ProtoReflectionDescriptorDatabase,
)


def main():
    target = sys.argv[1] if len(sys.argv) > 1 else "127.0.0.1:50051"
    with grpc.insecure_channel(target) as channel:
        database = ProtoReflectionDescriptorDatabase(channel)
        print("services:", ", ".join(sorted(database.get_services())))
        pool = descriptor_pool.DescriptorPool(database)
        method = pool.FindServiceByName("trackplan.v1.Planner").FindMethodByName("Plan")
        request_class = message_factory.GetMessageClass(method.input_type)
        response_class = message_factory.GetMessageClass(method.output_type)
        request = json_format.ParseDict(
            {
                "mapId": "warehouse",
                "start": {"x": 2, "y": 3, "yaw": 1.5708},
                "goal": {"x": 20, "y": 16, "yaw": 0},
                "omitPoses": True,
            },
            request_class(),
        )
        call = channel.unary_unary(
            "/trackplan.v1.Planner/Plan",
            request_serializer=request_class.SerializeToString,
            response_deserializer=response_class.FromString,
        )
        response = call(request, timeout=2.0)
        print(
            f"{len(response.segments)} segments, {response.stats.length:.2f} m, "
            f"map version {response.map_version}"
        )


if __name__ == "__main__":
    main()
