# swivel is stateless: replicas need no coordination, so the Service spreads REST calls over
# them and a WebSocket stays on the replica it connected to. One CPU-heavy job per replica
# (SWIVEL_BLOCKING_LIMIT=1 with a 1-CPU request); the HorizontalPodAutoscaler adds replicas.
#
# Shutdown (a rolling update, a node drain): on SIGTERM /readyz answers 503 at once, so the
# readiness probe (every 2 s) takes the pod out of the Service's endpoints while it still serves
# for SWIVEL_DRAIN; then it stops accepting and gives requests in flight and streamed plans
# SWIVEL_SHUTDOWN_GRACE to finish. terminationGracePeriodSeconds covers both and a margin
# (5 + 30 + 10 s), so the kubelet's SIGKILL never cuts what the grace would have let finish.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: swivel
  labels:
    app.kubernetes.io/name: swivel
    app.kubernetes.io/version: "0.1.0"
spec:
  replicas: 3
  revisionHistoryLimit: 5
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxSurge: 1
      maxUnavailable: 0
  selector:
    matchLabels:
      app.kubernetes.io/name: swivel
  template:
    metadata:
      labels:
        app.kubernetes.io/name: swivel
        app.kubernetes.io/version: "0.1.0"
      annotations:
        # Scraped on the metrics port, which the Service does not expose.
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
        prometheus.io/path: /metrics
    spec:
      automountServiceAccountToken: false
      terminationGracePeriodSeconds: 45
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: topology.kubernetes.io/zone
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: swivel
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: DoNotSchedule
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: swivel
      containers:
        - name: swivel
          # The version the image was built as (docker build -t swivel:0.1.0 .); a registry
          # would have it by digest.
          image: swivel:0.1.0
          imagePullPolicy: IfNotPresent
          args: ["serve"]
          env:
            - { name: SWIVEL_ADDR, value: "0.0.0.0:8080" }
            - { name: SWIVEL_METRICS_ADDR, value: "0.0.0.0:9090" }
            - { name: SWIVEL_BLOCKING_LIMIT, value: "1" }
            - { name: SWIVEL_DRAIN, value: "5" }
            - { name: SWIVEL_SHUTDOWN_GRACE, value: "30" }
            - { name: SWIVEL_REQUEST_TIMEOUT, value: "30" }
            - { name: SWIVEL_WRITE_TIMEOUT, value: "10" }
            # Below the 512Mi limit: the budget bounds what plans and undelivered answers hold
            # (WebSocket sessions included); the rest is the process itself (under 20 MiB idle).
            - { name: SWIVEL_MEMORY_BUDGET, value: "384MiB" }
            - { name: SWIVEL_LOG_FORMAT, value: json }
          ports:
            - { name: http, containerPort: 8080 }
            - { name: metrics, containerPort: 9090 }
          resources:
            requests: { cpu: "1", memory: 512Mi }
            limits: { cpu: "1", memory: 512Mi }
          # On the metrics port: answered outside the public port's concurrency limit, so an
          # overloaded replica is not taken for a dead one.
          readinessProbe:
            httpGet: { path: /readyz, port: metrics }
            periodSeconds: 2
            failureThreshold: 1
          livenessProbe:
            httpGet: { path: /healthz, port: metrics }
            periodSeconds: 10
            failureThreshold: 3
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            runAsNonRoot: true
            capabilities:
              drop: ["ALL"]
            seccompProfile:
              type: RuntimeDefault
