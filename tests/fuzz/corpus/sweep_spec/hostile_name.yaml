name: "../a\ntouch INJECTED"
base: base.yaml
seeds: [4294967296]
