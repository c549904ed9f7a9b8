"""The bundled examples, shipped inside the wheel as package data: the
example missions (`square.yaml`, `square_parallel.yaml`), their calibration
data (`calibration/`) and the simulated operator profiles (`operators.yaml`,
the default of `executive run --operator`). There is no code here;
`executive.examples` finds, lists and copies these files."""
