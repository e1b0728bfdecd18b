name: s
base: base.yaml
---
name: t
