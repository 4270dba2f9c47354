version: v2
modules:
  - path: proto
    excludes:
      - proto/third_party
    lint:
      use:
        - STANDARD
      # Long-running RPCs return google.longrunning.Operation (AIP-151), whose response and metadata types are
      # named by google.longrunning.operation_info; these two rules cannot hold for them.
      ignore_only:
        RPC_REQUEST_RESPONSE_UNIQUE:
          - proto/bridgeinspect/planner/v1/planner.proto
          - proto/bridgeinspect/quality_sim/v1/quality_sim.proto
          - proto/bridgeinspect/sfm/v1/sfm.proto
          - proto/bridgeinspect/detector/v1/detector.proto
          - proto/bridgeinspect/mapper/v1/mapper.proto
          - proto/bridgeinspect/bolt_tda/v1/bolt_tda.proto
          - proto/bridgeinspect/reporter/v1/reporter.proto
          - proto/bridgeinspect/gateway/v1/gateway.proto
        RPC_RESPONSE_STANDARD_NAME:
          - proto/bridgeinspect/planner/v1/planner.proto
          - proto/bridgeinspect/quality_sim/v1/quality_sim.proto
          - proto/bridgeinspect/sfm/v1/sfm.proto
          - proto/bridgeinspect/detector/v1/detector.proto
          - proto/bridgeinspect/mapper/v1/mapper.proto
          - proto/bridgeinspect/bolt_tda/v1/bolt_tda.proto
          - proto/bridgeinspect/reporter/v1/reporter.proto
          - proto/bridgeinspect/gateway/v1/gateway.proto
    breaking:
      use:
        - FILE
  - path: proto/third_party/googleapis
    lint:
      use:
        - MINIMAL
      ignore:
        - proto/third_party/googleapis/google
