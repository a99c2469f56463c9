5
--set seed=3
