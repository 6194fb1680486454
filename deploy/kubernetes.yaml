# swivel is stateless: run one process per core and let the Service spread the load.
#   kubectl apply -f deploy/kubernetes.yaml
# WebSocket clients stay on the replica they connected to; REST calls go anywhere.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: swivel
  labels: { app: swivel }
spec:
  replicas: 3
  selector:
    matchLabels: { app: swivel }
  template:
    metadata:
      labels: { app: swivel }
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "8080"
        prometheus.io/path: /metrics
    spec:
      # More than SWIVEL_SHUTDOWN_GRACE, so requests in flight finish before SIGKILL.
      terminationGracePeriodSeconds: 40
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
      containers:
        - name: swivel
          image: swivel:latest
          args: ["serve"]
          env:
            - { name: SWIVEL_ADDR, value: "0.0.0.0:8080" }
            - { name: SWIVEL_BLOCKING_LIMIT, value: "1" }
            - { name: SWIVEL_SHUTDOWN_GRACE, value: "30" }
            - { name: SWIVEL_REQUEST_TIMEOUT, value: "30" }
            - { name: SWIVEL_LOG_FORMAT, value: json }
          ports:
            - { name: http, containerPort: 8080 }
          resources:
            requests: { cpu: "1", memory: 256Mi }
            limits: { cpu: "1", memory: 1Gi }
          readinessProbe:
            httpGet: { path: /healthz, port: http }
            periodSeconds: 5
          livenessProbe:
            httpGet: { path: /healthz, port: http }
            periodSeconds: 10
            failureThreshold: 3
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
---
apiVersion: v1
kind: Service
metadata:
  name: swivel
spec:
  selector: { app: swivel }
  ports:
    - { name: http, port: 80, targetPort: http }
