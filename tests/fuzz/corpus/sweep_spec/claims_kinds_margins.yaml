# Claims with a kind per sweep and per claim and an equivalence margin (report/claims.hpp).
name: kinds
base: base.yaml
axes:
  - variants:
      - {label: "A", set: {loss.preset: chamfer_l2}, reference: {static: 0.5, slow: 0.8}}
      - {label: "B", set: {loss.preset: chamfer_l1}, reference: {static: 0.2, slow: 0.4}}
seeds: [0, 1, 2]
report:
  claim_kind: paper
  claims:
    - {claim: "B beats A", from: A, to: B, metrics: [static.mean, slow.mean]}
    - {claim: "B equals A on fast", from: A, to: B, metric: fast.mean, expect: lower, margin: 0.05, kind: diagnostic}
