apiVersion: v1
kind: Namespace
metadata:
  name: bridgeinspect-dev
  labels:
    # Every pod here runs non-root, read-only, without capabilities: the restricted profile admits them.
    pod-security.kubernetes.io/enforce: restricted
