# trackplan on Kubernetes: replicas behind a headless Service (gRPC keeps one HTTP/2
# connection per client, so balance per request on the client side — grpc round_robin over
# the Service's DNS records — or put a proxy such as Envoy in front), gRPC health probes,
# maps and vehicles on one shared read-write volume (a put on one replica is written there
# and loaded by the others within the reload interval), and a grace period longer than the
# server's own drain delay plus grace period.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: trackplan
  labels: {app: trackplan}
spec:
  replicas: 3
  selector:
    matchLabels: {app: trackplan}
  template:
    metadata:
      labels: {app: trackplan}
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
        prometheus.io/path: /metrics
    spec:
      terminationGracePeriodSeconds: 20
      containers:
        - name: trackplan
          image: trackplan:latest
          args: ["--workers", "0", "--queue", "16", "--drain-delay-ms", "3000", "--grace-period-ms", "10000"]
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: metrics, containerPort: 9090}
          resources:
            # One planning worker per core; the request sets the pool size the node grants.
            requests: {cpu: "2", memory: 512Mi}
            limits: {cpu: "2", memory: 2Gi}
          readinessProbe:
            grpc: {port: 50051, service: trackplan.v1.Planner}
            periodSeconds: 2
          livenessProbe:
            grpc: {port: 50051}
            periodSeconds: 10
            failureThreshold: 3
          startupProbe:
            grpc: {port: 50051}
            periodSeconds: 1
            failureThreshold: 60
          volumeMounts:
            - {name: shared, mountPath: /srv/trackplan/maps, subPath: maps}
            - {name: shared, mountPath: /srv/trackplan/vehicles, subPath: vehicles}
      volumes:
        - name: shared
          persistentVolumeClaim: {claimName: trackplan-shared}
---
apiVersion: v1
kind: Service
metadata:
  name: trackplan
spec:
  clusterIP: None
  selector: {app: trackplan}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc, appProtocol: grpc}
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: trackplan-shared
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests: {storage: 1Gi}
