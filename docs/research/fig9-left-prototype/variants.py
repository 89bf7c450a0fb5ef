LOCAL = dict(S=7, K=5, where='all', pos_var=0.001, d_mode='gauss', d_var=0.001)
def loc(**kw): return dict(LOCAL, **kw)
VARIANTS = {
    # paper
    'V0_paper_local': dict(families=[LOCAL]),
    # 1: per-block variance, grasp-axis block wide (all sequences)
    'V1_dvar0.1': dict(families=[loc(d_var=0.1)]),
    'V1_dvar0.5': dict(families=[loc(d_var=0.5)]),
    'V1_dvar2': dict(families=[loc(d_var=2.0)]),
    'V1c_dvar2_consistent': dict(families=[loc(d_var=2.0, d_mode='gauss_consistent')]),
    # 2: local + extra wide sequences
    'V2_L+3gauss2': dict(families=[LOCAL, loc(S=3, d_var=2.0)]),
    'V2_L+3gauss2cons': dict(families=[LOCAL, loc(S=3, d_var=2.0, d_mode='gauss_consistent')]),
    'V2_L+3sphU': dict(families=[LOCAL, loc(S=3, d_mode='sphere_uniform')]),
    'V2_L+3sphC': dict(families=[LOCAL, loc(S=3, d_mode='sphere_consistent')]),
    # 3: extra sequences at the ends only
    'V3_L+ends3opp60': dict(families=[LOCAL, loc(S=3, where='ends', d_mode='sphere_opposite', cone_deg=60)]),
    'V3_L+ends7opp60': dict(families=[LOCAL, loc(S=7, where='ends', d_mode='sphere_opposite', cone_deg=60)]),
    'V3_L+ends7sphU': dict(families=[LOCAL, loc(S=7, where='ends', d_mode='sphere_uniform')]),
    'V3_L+ends3gauss2': dict(families=[LOCAL, loc(S=3, where='ends', d_var=2.0)]),
    # 5: longer K on the wide family
    'V5_L+3sphC_K10': dict(families=[LOCAL, loc(S=3, K=10, d_mode='sphere_consistent')]),
    'V5_L+ends7opp60_K10': dict(families=[LOCAL, loc(S=7, K=10, where='ends', d_mode='sphere_opposite', cone_deg=60)]),
}
SPHC = loc(S=3, d_mode='sphere_consistent')
VARIANTS.update({
    'V6_L+3sphC_wt0.3': dict(families=[LOCAL, dict(SPHC, weight=0.3)]),
    'V6_L+3sphC_wt0.1': dict(families=[LOCAL, dict(SPHC, weight=0.1)]),
    'V6_L+3sphC_K10_wt0.3': dict(families=[LOCAL, dict(SPHC, K=10, weight=0.3)]),
    'V6_L+3sphC_K10_wt0.1': dict(families=[LOCAL, dict(SPHC, K=10, weight=0.1)]),
    'V7_L+3sphC_ws0.3': dict(families=[LOCAL, SPHC], w_scale=0.3),
    'V7_L+3sphC_ws0.5': dict(families=[LOCAL, SPHC], w_scale=0.5),
    'V7_L+3sphC_K10_ws0.5': dict(families=[LOCAL, dict(SPHC, K=10)], w_scale=0.5),
    'V8_L+3sphC_R2000': dict(families=[LOCAL, SPHC], R=2000),
})
SPHC10 = dict(SPHC, K=10)
VARIANTS.update({
    'V9_local_dnorm': dict(families=[dict(LOCAL, d_norm=True)]),
    'V9_local_tangent': dict(families=[dict(LOCAL, tangent=True)]),
    'V9_local_dnorm_tangent': dict(families=[dict(LOCAL, d_norm=True, tangent=True)]),
    'V10_L+3sphC_K10_wsd0.5': dict(families=[LOCAL, SPHC10], w_scale_d=0.5),
    'V10_L+3sphC_K10_wsd1': dict(families=[LOCAL, SPHC10], w_scale_d=1.0),
    'V10_L+3sphC_K10_wsx0.5': dict(families=[LOCAL, SPHC10], w_scale_d=0.5, w_scale_pos=0.5),
    'V10_L+3sphC_K10_wsx1': dict(families=[LOCAL, SPHC10], w_scale_d=1.0, w_scale_pos=1.0),
    'V11_L+3sphC_K5_k0': dict(families=[LOCAL, dict(SPHC, k0=0)]),
    'V11_L+3sphC_K10_tangent': dict(families=[dict(LOCAL, tangent=True), dict(SPHC10, tangent=True)]),
    'V10_local_wsd1': dict(families=[LOCAL], w_scale_d=1.0),
    'V10_local_wsx1': dict(families=[LOCAL], w_scale_d=1.0, w_scale_pos=1.0),
})
def flow(**kw): return dict(loc(S=3, K=5, d_mode='sphere_consistent', flow=True, v_max=0.3, lam=5.0), **kw)
VARIANTS.update({
    'F1_L+3flowC_v0.3': dict(families=[LOCAL, flow()]),
    'F1_L+3flowC_v0.1': dict(families=[LOCAL, flow(v_max=0.1)]),
    'F1_L+3flowC_v1': dict(families=[LOCAL, flow(v_max=1.0)]),
    'F1_L+3flowC_v0.3_min20': dict(families=[LOCAL, flow(min_angle_deg=20)]),
    'F1_Ln+3flowC_v0.3': dict(families=[dict(LOCAL, d_norm=True), flow()]),
    'F1_Ln+7flowC_v0.3': dict(families=[dict(LOCAL, d_norm=True), flow(S=7)]),
})
LN = dict(LOCAL, d_norm=True)
VARIANTS.update({
    # hemisphere-consistent SP sequences, K=10, down-weighted, local block on the sphere
    'H1_Ln+3sphC_K10_wt0.1': dict(families=[LN, dict(SPHC10, weight=0.1)]),
    'H1_Ln+3sphC_K10_wt0.1_R2000': dict(families=[LN, dict(SPHC10, weight=0.1)], R=2000),
    'H1_L+3sphC_K10_wt0.1_R2000': dict(families=[LOCAL, dict(SPHC10, weight=0.1)], R=2000),
    'H1_Ln+1sphC_K10': dict(families=[LN, dict(SPHC10, S=1)]),
    'H1_Ln+1sphC_K10_wt0.3': dict(families=[LN, dict(SPHC10, S=1, weight=0.3)]),
    'H1_Ln+3sphC_K10_k0_wt0.1': dict(families=[LN, dict(SPHC10, k0=0, weight=0.1)]),
    # symmetric 60 deg caps: middle attracts within 60 deg of d, ends repel within 60 deg of -d
    'G1_Ln+mid3cap60+end3opp60_K10': dict(families=[LN, loc(S=3, K=10, where='middle', d_mode='sphere_cap', cone_deg=60),
                                                   loc(S=3, K=10, where='ends', d_mode='sphere_opposite', cone_deg=60)]),
    'G1_Ln+mid3cap90+end3opp90_K10': dict(families=[LN, loc(S=3, K=10, where='middle', d_mode='sphere_cap', cone_deg=90),
                                                   loc(S=3, K=10, where='ends', d_mode='sphere_opposite', cone_deg=90)]),
    'G1_Ln+mid3cap60+end3opp60_K10_wt0.3': dict(families=[LN, loc(S=3, K=10, where='middle', d_mode='sphere_cap', cone_deg=60, weight=0.3),
                                                   loc(S=3, K=10, where='ends', d_mode='sphere_opposite', cone_deg=60, weight=0.3)]),
})
VARIANTS.update({
    'W1_Ln+3sphC_K10_min45_wt0.1': dict(families=[LN, dict(SPHC10, min_angle_deg=45, weight=0.1)]),
    'W1_Ln+3sphC_K10_kmax5_wt0.1': dict(families=[LN, dict(SPHC10, kmax=5, weight=0.1)]),
    'W1_Ln+3sphC_K10_min45_kmax6_wt0.1': dict(families=[LN, dict(SPHC10, min_angle_deg=45, kmax=6, weight=0.1)]),
    'W1_Ln+3sphC_K10_min45_kmax6_wt0.3': dict(families=[LN, dict(SPHC10, min_angle_deg=45, kmax=6, weight=0.3)]),
})
def pot(**kw): return dict(loc(S=3, K=5, d_mode='potential', lam=2.0), **kw)
VARIANTS.update({
    'P1_Ln+3pot_lam2': dict(families=[LN, pot()]),
    'P1_Ln+3pot_lam1': dict(families=[LN, pot(lam=1.0)]),
    'P1_Ln+3pot_lam5': dict(families=[LN, pot(lam=5.0)]),
    'P1_Ln+3pot_lam2_wt0.3': dict(families=[LN, pot(weight=0.3)]),
    'P1_L+3pot_lam2': dict(families=[LOCAL, pot()]),
    'P1_Ln+3pot_lam2_K10': dict(families=[LN, pot(K=10)]),
})
VARIANTS.update({
    # wide families excluded from the position outputs (weight_pos = 0)
    'Q1_Ln+3sphC_K10_wt0.1_np': dict(families=[LN, dict(SPHC10, weight=0.1, weight_pos=0.0)]),
    'Q1_Ln+3sphC_K10_wt0.3_np': dict(families=[LN, dict(SPHC10, weight=0.3, weight_pos=0.0)]),
    'Q1_Ln+3sphC_K10_np': dict(families=[LN, dict(SPHC10, weight_pos=0.0)]),
    'Q1_Ln+3pot_lam2_np': dict(families=[LN, pot(weight_pos=0.0)]),
    'Q1_Ln+3pot_lam2_wt0.3_np': dict(families=[LN, pot(weight=0.3, weight_pos=0.0)]),
    'Q1_Ln+3sphC_K5_np': dict(families=[LN, dict(SPHC, weight_pos=0.0)]),
})
H1 = dict(SPHC10, weight=0.1)
VARIANTS.update({
    'H2_H1_wspos0.35': dict(families=[LN, H1], w_scale_pos=0.35),
    'H2_H1_wspos0.5': dict(families=[LN, H1], w_scale_pos=0.5),
    'H2_H1_alpha1e-8': dict(families=[LN, H1], alpha=1e-8),
    'H2_H1_margin0.3': dict(families=[LN, dict(H1, ends_margin=0.3)]),
    'H2_H1_margin0.35': dict(families=[LN, dict(H1, ends_margin=0.35)]),
    'H2_H1_wsp0.15': dict(families=[LN, H1], w_scale=0.15, w_scale_pos=0.2, w_scale_d=0.2),
})
def rep(**kw): return dict(loc(S=7, K=5, where='ends', d_mode='repel', d_var=0.001, d_norm=True), **kw)
VARIANTS.update({
    'R1_Ln+ends7rep': dict(families=[LN, rep()]),
    'R1_Ln+ends7rep_wt0.5': dict(families=[LN, rep(weight=0.5)]),
    'R1_Ln+ends7rep_var0.01': dict(families=[LN, rep(d_var=0.01)]),
    'R1_Ln+ends7rep_var0.01_wt0.3': dict(families=[LN, rep(d_var=0.01, weight=0.3)]),
    'R1_Ln+ends7rep_m0.3': dict(families=[LN, rep(ends_margin=0.3)]),
})
VARIANTS.update({
    'H3_wsp0.1': dict(families=[LN, H1], w_scale=0.1, w_scale_pos=0.2, w_scale_d=0.2),
    'H3_wsp0.15_m0.3': dict(families=[LN, dict(H1, ends_margin=0.3)], w_scale=0.15, w_scale_pos=0.2, w_scale_d=0.2),
    'H3_wsp0.15_x0.25': dict(families=[LN, H1], w_scale=0.15, w_scale_pos=0.25, w_scale_d=0.25),
    'H3_wsp0.1_x0.25': dict(families=[LN, H1], w_scale=0.1, w_scale_pos=0.25, w_scale_d=0.25),
    'V9_local_dnorm_wsp0.15': dict(families=[LN], w_scale=0.15, w_scale_pos=0.2, w_scale_d=0.2),
})
WSP = dict(w_scale=0.15, w_scale_pos=0.2, w_scale_d=0.2)
VARIANTS.update({
    'H4_wsp0.15_wt0.05': dict(families=[LN, dict(H1, weight=0.05)], **WSP),
    'H4_wsp0.15_S7wt0.05': dict(families=[LN, dict(H1, S=7, weight=0.05)], **WSP),
    'H4_wsp0.12': dict(families=[LN, H1], w_scale=0.12, w_scale_pos=0.2, w_scale_d=0.2),
    'H4_wsp0.15_K15': dict(families=[LN, dict(H1, K=15)], **WSP),
})
VARIANTS.update({
    'H4_wsp0.15_wt0.03': dict(families=[LN, dict(H1, weight=0.03)], **WSP),
    'H4_wsp0.15_wt0.05_m0.3': dict(families=[LN, dict(H1, weight=0.05, ends_margin=0.3)], **WSP),
})
VARIANTS.update({
    'H4_ws0.2_wt0.05': dict(families=[LN, dict(H1, weight=0.05)]),
    'H4_wsp0.15_wt0.01': dict(families=[LN, dict(H1, weight=0.01)], **WSP),
    'H4_wsp0.15_wt0.05_localraw': dict(families=[LOCAL, dict(H1, weight=0.05)], **WSP),
})
VARIANTS.update({
    'H4_wsp0.15_wt0.02': dict(families=[LN, dict(H1, weight=0.02)], **WSP),
})
