#!/usr/bin/env python3
"""Markdown table of a kc sweep against Table I: python3 docs/sweep_table.py PRESET
(reads recordings/PRESET-kc<KC>.results/{results,run}.json)."""
import json, sys, re
table1 = {0:(0,2.52,11.7,0.507),5:(0.17,2.52,11.8,0.523),10:(0.33,2.512,11.8,0.555),25:(0.81,2.494,11.9,0.583),
          33:(1.05,2.510,12.0,0.582),50:(1.50,2.453,12.6,0.613),75:(2.22,2.367,13.8,0.667),100:(2.85,2.259,16.0,0.713),200:(4.86,None,None,None)}
preset = sys.argv[1]
def pm(v, s=1.0, d=2):
    return "n/a" if v is None else f"{v[0]*s:.{d}f} ± {v[1]*s:.{d}f}"
print("| kc [N/m] | Bo (Table I) | Bo | Rs − Rc top [mm] | W top [mm] | β (Table I) | β | W_top eq. 7 [mm] (Table I) | W_top [mm] | γ (Table I) | γ | α | f0 | f'_com, f'_ten, f'_neu at the deepest level [mN] | wall [s] |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for kc in [0,5,10,25,33,50,75,100,200]:
    d = f"recordings/{preset}-kc{kc}.results"
    try:
        r = json.load(open(d + "/results.json")); c = json.load(open(d + "/run.json"))
    except Exception as e:
        continue
    t = table1[kc]
    top = r.get("top")
    lv = [l for l in r["band_levels"] if l["contacts"] > 0]
    fp = "n/a"
    if lv:
        l = lv[0]
        fp = f"{l['f_prime_compressive']*1e3:+.2f}, {l['f_prime_tensile']*1e3:+.2f}, {l['f_prime_neutral']*1e3:+.2f}"
    fmt = lambda x, f="{:.3g}": "–" if x is None else f.format(x)
    print(f"| {kc} | {t[0]} | {r['bond_number']:.2f} | {r['rs_minus_rc_top']*1e3 if r.get('rs_minus_rc_top') is not None else float('nan'):.2f} | "
          f"{top['width']*1e3:.2f} ± {top['width_error']*1e3:.2f} | {fmt(t[1])} | {pm(r.get('beta'))} | {fmt(t[2])} | {pm(r.get('ries_width_top'),1e3,1)} | {fmt(t[3])} | {pm(r.get('ries_gamma'))} | "
          f"{pm(r['band_pdfs'].get('alpha'))} | {pm(r['band_pdfs'].get('f0'))} | {fp} | {c['wall_seconds']:.0f} |")
