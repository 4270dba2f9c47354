# Two Zenoh routers (zenohd), each linked to the other, so the bus survives one router's loss or drain. Every
# pod lists both in BRIDGEINSPECT_ZENOH_CONNECT (config.env) and its session moves to the other when one goes.
apiVersion: v1
kind: ConfigMap
metadata:
  name: zenoh-router-a
  labels:
    app.kubernetes.io/name: zenoh-router-a
    app.kubernetes.io/part-of: bridgeinspect
data:
  zenohd.json5: |
    {
      mode: "router",
      listen: { endpoints: ["tcp/0.0.0.0:7447"] },
      connect: { endpoints: ["tcp/zenoh-router-b:7447"] },
      scouting: { multicast: { enabled: false } },
    }
---
apiVersion: v1
kind: ConfigMap
metadata:
  name: zenoh-router-b
  labels:
    app.kubernetes.io/name: zenoh-router-b
    app.kubernetes.io/part-of: bridgeinspect
data:
  zenohd.json5: |
    {
      mode: "router",
      listen: { endpoints: ["tcp/0.0.0.0:7447"] },
      connect: { endpoints: ["tcp/zenoh-router-a:7447"] },
      scouting: { multicast: { enabled: false } },
    }
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: zenoh-router-a
  labels:
    app.kubernetes.io/name: zenoh-router-a
    app.kubernetes.io/component: event-bus
    app.kubernetes.io/part-of: bridgeinspect
spec:
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: zenoh-router-a
  template:
    metadata:
      labels:
        app.kubernetes.io/name: zenoh-router-a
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
      # The two routers on different nodes (and zones where there are several).
      topologySpreadConstraints:
      - maxSkew: 1
        topologyKey: kubernetes.io/hostname
        whenUnsatisfiable: DoNotSchedule
        labelSelector:
          matchLabels:
            app.kubernetes.io/component: event-bus
      containers:
      - name: zenohd
        image: eclipse/zenoh:1.10.2
        imagePullPolicy: IfNotPresent
        args:
        - -c
        - /etc/zenoh/zenohd.json5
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
            cpu: 250m
            memory: 128Mi
          limits:
            memory: 1Gi
        securityContext:
          allowPrivilegeEscalation: false
          readOnlyRootFilesystem: true
          capabilities:
            drop:
            - ALL
        volumeMounts:
        - name: config
          mountPath: /etc/zenoh
          readOnly: true
      volumes:
      - name: config
        configMap:
          name: zenoh-router-a
---
apiVersion: v1
kind: Service
metadata:
  name: zenoh-router-a
  labels:
    app.kubernetes.io/name: zenoh-router-a
    app.kubernetes.io/component: event-bus
    app.kubernetes.io/part-of: bridgeinspect
spec:
  selector:
    app.kubernetes.io/name: zenoh-router-a
  ports:
  - name: zenoh
    port: 7447
    targetPort: zenoh
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: zenoh-router-b
  labels:
    app.kubernetes.io/name: zenoh-router-b
    app.kubernetes.io/component: event-bus
    app.kubernetes.io/part-of: bridgeinspect
spec:
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: zenoh-router-b
  template:
    metadata:
      labels:
        app.kubernetes.io/name: zenoh-router-b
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
      # The two routers on different nodes (and zones where there are several).
      topologySpreadConstraints:
      - maxSkew: 1
        topologyKey: kubernetes.io/hostname
        whenUnsatisfiable: DoNotSchedule
        labelSelector:
          matchLabels:
            app.kubernetes.io/component: event-bus
      containers:
      - name: zenohd
        image: eclipse/zenoh:1.10.2
        imagePullPolicy: IfNotPresent
        args:
        - -c
        - /etc/zenoh/zenohd.json5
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
            cpu: 250m
            memory: 128Mi
          limits:
            memory: 1Gi
        securityContext:
          allowPrivilegeEscalation: false
          readOnlyRootFilesystem: true
          capabilities:
            drop:
            - ALL
        volumeMounts:
        - name: config
          mountPath: /etc/zenoh
          readOnly: true
      volumes:
      - name: config
        configMap:
          name: zenoh-router-b
---
apiVersion: v1
kind: Service
metadata:
  name: zenoh-router-b
  labels:
    app.kubernetes.io/name: zenoh-router-b
    app.kubernetes.io/component: event-bus
    app.kubernetes.io/part-of: bridgeinspect
spec:
  selector:
    app.kubernetes.io/name: zenoh-router-b
  ports:
  - name: zenoh
    port: 7447
    targetPort: zenoh
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: zenoh-routers
  labels:
    app.kubernetes.io/part-of: bridgeinspect
spec:
  maxUnavailable: 1  # a drain takes one router at a time
  selector:
    matchLabels:
      app.kubernetes.io/component: event-bus
---
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: zenoh-routers
  labels:
    app.kubernetes.io/part-of: bridgeinspect
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/component: event-bus
  policyTypes:
  - Ingress
  ingress:
  - from:
    - podSelector:
        matchLabels:
          app.kubernetes.io/part-of: bridgeinspect
    ports:
    - port: zenoh
