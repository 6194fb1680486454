# The public port only: /metrics, /healthz and /readyz are on the pods' metrics port (9090),
# which this Service does not expose (Prometheus scrapes the pods directly).
apiVersion: v1
kind: Service
metadata:
  name: swivel
  labels:
    app.kubernetes.io/name: swivel
spec:
  selector:
    app.kubernetes.io/name: swivel
  ports:
    - { name: http, port: 80, targetPort: http }
