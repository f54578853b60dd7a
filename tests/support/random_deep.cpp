// placeholder: random deep image generators, filled in by the flatten work
