{component: {name: w, params: {steps: 1, rate: 1.0, tags: [], name: "~"}}}
--set component.params.mode=fast
