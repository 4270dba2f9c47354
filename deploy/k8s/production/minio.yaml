# MinIO distributed over 4 pods with one volume each (erasure coded: reads survive 2 lost drives, writes 1).
# Root credentials come from the Secret bridgeinspect-minio-root; the services use bridgeinspect-s3, a MinIO
# user limited to the bucket (deploy/README.md). To use an external S3 instead, drop this file from the
# kustomization and set BRIDGEINSPECT_S3_ENDPOINT / _S3_SECURE / _S3_REGION in config.env.
apiVersion: v1
kind: Service
metadata:
  name: minio-hl
  labels:
    app.kubernetes.io/name: minio
    app.kubernetes.io/component: object-store
    app.kubernetes.io/part-of: bridgeinspect
spec:
  clusterIP: None
  # The nodes find each other by name before any is ready (a distributed MinIO starts only with a quorum).
  publishNotReadyAddresses: true
  selector:
    app.kubernetes.io/name: minio
  ports:
  - name: s3
    port: 9000
    targetPort: s3
---
apiVersion: v1
kind: Service
metadata:
  name: minio
  labels:
    app.kubernetes.io/name: minio
    app.kubernetes.io/component: object-store
    app.kubernetes.io/part-of: bridgeinspect
spec:
  selector:
    app.kubernetes.io/name: minio
  ports:
  - name: s3
    port: 9000
    targetPort: s3
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: minio
  labels:
    app.kubernetes.io/name: minio
    app.kubernetes.io/component: object-store
    app.kubernetes.io/part-of: bridgeinspect
spec:
  serviceName: minio-hl
  replicas: 4
  podManagementPolicy: Parallel
  selector:
    matchLabels:
      app.kubernetes.io/name: minio
  template:
    metadata:
      labels:
        app.kubernetes.io/name: minio
        app.kubernetes.io/component: object-store
        app.kubernetes.io/part-of: bridgeinspect
    spec:
      automountServiceAccountToken: false
      enableServiceLinks: false  # a MINIO_PORT variable would be read by MinIO itself
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
      - maxSkew: 1
        topologyKey: kubernetes.io/hostname
        whenUnsatisfiable: DoNotSchedule
        labelSelector:
          matchLabels:
            app.kubernetes.io/name: minio
      containers:
      - name: minio
        image: bridgeinspect/minio:v0.0.0-20260212201848-7aac2a2c5b7c
        imagePullPolicy: IfNotPresent
        command:
        - /usr/local/bin/minio
        args:
        - server
        - http://minio-{0...3}.minio-hl.$(POD_NAMESPACE).svc.cluster.local/data
        - --address
        - :9000
        - --quiet
        env:
        - name: POD_NAMESPACE
          valueFrom:
            fieldRef:
              fieldPath: metadata.namespace
        - name: MINIO_ROOT_USER
          valueFrom:
            secretKeyRef:
              name: bridgeinspect-minio-root
              key: user
        - name: MINIO_ROOT_PASSWORD
          valueFrom:
            secretKeyRef:
              name: bridgeinspect-minio-root
              key: password
        - name: MINIO_BROWSER
          value: "off"
        - name: MINIO_UPDATE
          value: "off"
        ports:
        - name: s3
          containerPort: 9000
        readinessProbe:
          httpGet:
            path: /minio/health/ready
            port: s3
          periodSeconds: 5
          failureThreshold: 2
        livenessProbe:
          httpGet:
            path: /minio/health/live
            port: s3
          periodSeconds: 20
          failureThreshold: 3
        resources:
          requests:
            cpu: "1"
            memory: 2Gi
          limits:
            memory: 8Gi
        securityContext:
          allowPrivilegeEscalation: false
          readOnlyRootFilesystem: true
          capabilities:
            drop:
            - ALL
        volumeMounts:
        - name: data
          mountPath: /data
        - name: tmp
          mountPath: /tmp
      volumes:
      - name: tmp
        emptyDir:
          sizeLimit: 1Gi
  volumeClaimTemplates:
  - metadata:
      name: data
    spec:
      accessModes:
      - ReadWriteOnce
      resources:
        requests:
          storage: 500Gi
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: minio
  labels:
    app.kubernetes.io/name: minio
    app.kubernetes.io/part-of: bridgeinspect
spec:
  maxUnavailable: 1  # writes keep their quorum with one node down
  selector:
    matchLabels:
      app.kubernetes.io/name: minio
---
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: minio
  labels:
    app.kubernetes.io/name: minio
    app.kubernetes.io/part-of: bridgeinspect
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: minio
  policyTypes:
  - Ingress
  ingress:
  - from:
    - podSelector:
        matchLabels:
          app.kubernetes.io/part-of: bridgeinspect
    ports:
    - port: s3
