duration_s: 0.05
controller: pr
# ÿþ
