name: fuzz
seed: 3
component:
  name: widget
  params:
    enabled: true
    steps: 20
    rate: 0.25
    mode: slow
    weights: [0.5, 1.5]
    sizes: [1, 2, 3]
    tags: [a, c]
--set component.params.scale=2.5
--set component.params.name="a b"
