# One Zenoh router for the dev overlay: bridgeinspect-core's own (`python -m bridgeinspect.core.router`,
# eclipse-zenoh as locked in uv.lock), so the router speaks exactly the services' Zenoh version.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: zenoh-router
  labels:
    app.kubernetes.io/name: zenoh-router
    app.kubernetes.io/component: event-bus
    app.kubernetes.io/part-of: bridgeinspect
spec:
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: zenoh-router
  template:
    metadata:
      labels:
        app.kubernetes.io/name: zenoh-router
        app.kubernetes.io/component: event-bus
        app.kubernetes.io/part-of: bridgeinspect
    spec:
      automountServiceAccountToken: false
      enableServiceLinks: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
      - name: zenoh-router
        image: bridgeinspect/zenoh-router:0.1.0
        imagePullPolicy: IfNotPresent
        command:
        - /opt/venv/bin/python
        - -m
        - bridgeinspect.core.router
        args:
        - --listen
        - tcp/0.0.0.0:7447
        ports:
        - name: zenoh
          containerPort: 7447
        readinessProbe:
          tcpSocket:
            port: zenoh
          periodSeconds: 5
        livenessProbe:
          tcpSocket:
            port: zenoh
          periodSeconds: 20
          failureThreshold: 3
        resources:
          requests:
            cpu: 100m
            memory: 128Mi
          limits:
            memory: 512Mi
        securityContext:
          allowPrivilegeEscalation: false
          readOnlyRootFilesystem: true
          capabilities:
            drop:
            - ALL
        volumeMounts:
        - name: tmp
          mountPath: /tmp
      volumes:
      - name: tmp
        emptyDir:
          sizeLimit: 64Mi
---
apiVersion: v1
kind: Service
metadata:
  name: zenoh-router
  labels:
    app.kubernetes.io/name: zenoh-router
    app.kubernetes.io/component: event-bus
    app.kubernetes.io/part-of: bridgeinspect
spec:
  selector:
    app.kubernetes.io/name: zenoh-router
  ports:
  - name: zenoh
    port: 7447
    targetPort: zenoh
---
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: zenoh-router
  labels:
    app.kubernetes.io/name: zenoh-router
    app.kubernetes.io/part-of: bridgeinspect
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: zenoh-router
  policyTypes:
  - Ingress
  ingress:
  - from:
    - podSelector:
        matchLabels:
          app.kubernetes.io/part-of: bridgeinspect
    ports:
    - port: zenoh
