# One address for the replicas. The stateless step form (/v1/regress, /v1/step) needs no
# affinity; for server-held sessions see README.md.
apiVersion: v1
kind: Service
metadata:
  name: slv-server
  labels: {app.kubernetes.io/name: slv-server}
spec:
  selector: {app.kubernetes.io/name: slv-server}
  ports:
    - {name: http, port: 8080, targetPort: http}
  # For the session form instead (breaks behind NAT and proxies; routing by session id at an
  # ingress is better):
  # sessionAffinity: ClientIP
  # sessionAffinityConfig: {clientIP: {timeoutSeconds: 600}}
