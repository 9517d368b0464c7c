duration_s: 0.05
controller: pr
initial:
  inverter_plant: {l_th: 0}
