/* Analyses the reconstructed sample through the C API with three option sets, prints every
 * parameter (%.17g, so the harness can compare with the Rust API bit for bit; NaN for undefined
 * ones), and writes analysis.json with its plots and haptic card.
 *
 * usage: analyze CAPTURE_DIR OUT_DIR */
#include "common.h"

/* Every field of mt_analysis, in order. */
#define MT_ANALYSIS_FIELDS(X)                                                                   \
    X(s_filter_mm) X(l_filter_mm) X(sa_um) X(sq_um) X(ssk) X(sku) X(sp_um) X(sv_um) X(sz_um)     \
    X(sdq) X(sdr_percent) X(sal_mm) X(str) X(std_deg) X(sk_um) X(spk_um) X(svk_um)              \
    X(smr1_percent) X(smr2_percent) X(vmp_ml_m2) X(vmc_ml_m2) X(vvc_ml_m2) X(vvv_ml_m2)          \
    X(spd_per_mm2) X(spc_per_mm) X(dominant_period_mm) X(dominant_direction_deg)                \
    X(lay_direction_deg) X(psd_slope) X(hurst_exponent)

static void print_analysis(const mt_texture *texture, const mt_analysis_options *options,
                           const char *tag) {
    mt_analysis analysis;
    CHECK(mt_analyze(texture, options, &analysis));
    printf("analysis %s", tag);
#define PRINT_FIELD(name) printf(" " #name " %.17g", analysis.name);
    MT_ANALYSIS_FIELDS(PRINT_FIELD)
#undef PRINT_FIELD
    printf("\n");
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s CAPTURE_DIR OUT_DIR\n", argv[0]);
        return 2;
    }
    mt_capture *capture = NULL;
    CHECK(mt_capture_open(argv[1], &capture));
    mt_reconstruct_options reconstruct_options = mt_reconstruct_options_default();
    mt_reconstruction *reconstruction = NULL;
    CHECK(mt_reconstruct(capture, &reconstruct_options, NULL, NULL, NULL, &reconstruction));
    mt_capture_free(capture);
    const mt_texture *texture = mt_reconstruction_texture(reconstruction);

    mt_analysis_options options = mt_analysis_options_default();
    print_analysis(texture, &options, "default");
    options.form = MT_FORM_POLYNOMIAL;
    options.form_degree = 2;
    options.s_filter_mm = 0.05;
    options.l_filter_mm = 2.5;
    print_analysis(texture, &options, "poly2_s0.05_l2.5");
    options = mt_analysis_options_default();
    options.form = MT_FORM_NONE;
    options.iso_nesting = 1;
    print_analysis(texture, &options, "none_iso");

    char folder[4096];
    snprintf(folder, sizeof folder, "%s/analysis", argv[2]);
    mt_analysis_export_options export_options = mt_analysis_export_options_default();
    export_options.speed_mm_s = 50.0;
    options = mt_analysis_options_default();
    CHECK(mt_write_analysis(texture, &options, folder, &export_options));
    mt_reconstruction_free(reconstruction);
    printf("done\n");
    return 0;
}
