name: fuzz
seed: 3
component:
  name: widget
  params:
  ? enabled: true
    stexs: 20 b"
