/* The safety promise through the C ABI: no option value aborts the host or panics (every numeric
 * field of the option structs walked through 0, negatives, NaN, ±inf, 1e300 and the type's
 * extremes); a cut-off longer than the field is a parameter error, not an allocation; attractors
 * must be finite; a library export never replaces the library; the memory budget refuses before
 * the work with the amount needed.
 *
 * Usage: safety CAPTURE_DIR SCRATCH_DIR. Prints "safety: N checks, F failures". */
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "expect.h"

static const double DOUBLES[] = {0.0,     -1.0,     NAN,     INFINITY, -INFINITY, 1e300,
                                 -1e300,  DBL_MAX,  -DBL_MAX, DBL_MIN,  5e-324,    1e-300};
#define N_DOUBLES (sizeof DOUBLES / sizeof DOUBLES[0])
static const size_t SIZES[] = {0, 1, 2, 3, SIZE_MAX, SIZE_MAX / 2, (size_t)UINT32_MAX + 1};
#define N_SIZES (sizeof SIZES / sizeof SIZES[0])
static const uint32_t U32S[] = {0, 1, 11, 255, UINT32_MAX};
#define N_U32S (sizeof U32S / sizeof U32S[0])

/* The budget every walked call runs under: a value that would need more is refused. */
#define WALK_BUDGET_MIB 2048

static int walked;

/* A walked call's outcome: anything but a panic (the process surviving is the other check). */
static void survived(const char *what, const char *field, double value, mt_status status) {
    ++checks;
    ++walked;
    if (status == MT_STATUS_PANIC) {
        ++failures;
        printf("FAIL %s with %s = %g: a panic: %s\n", what, field, value, last_error());
    }
}

struct field {
    const char *name;
    size_t offset;
};
#define FIELD(type, name) {#name, offsetof(type, name)}

static void walk_analysis(const mt_texture *texture) {
    const struct field doubles[] = {FIELD(mt_analysis_options, s_filter_mm),
                                    FIELD(mt_analysis_options, l_filter_mm)};
    const struct field u32s[] = {FIELD(mt_analysis_options, form),
                                 FIELD(mt_analysis_options, form_degree)};
    for (size_t f = 0; f < sizeof doubles / sizeof doubles[0]; ++f) {
        for (size_t v = 0; v < N_DOUBLES; ++v) {
            mt_analysis_options options = mt_analysis_options_default();
            options.max_memory_mib = WALK_BUDGET_MIB;
            *(double *)((char *)&options + doubles[f].offset) = DOUBLES[v];
            mt_analysis analysis;
            survived("mt_analyze", doubles[f].name, DOUBLES[v], mt_analyze(texture, &options, &analysis));
        }
    }
    for (size_t f = 0; f < sizeof u32s / sizeof u32s[0]; ++f) {
        for (size_t v = 0; v < N_U32S; ++v) {
            mt_analysis_options options = mt_analysis_options_default();
            options.max_memory_mib = WALK_BUDGET_MIB;
            *(uint32_t *)((char *)&options + u32s[f].offset) = U32S[v];
            mt_analysis analysis;
            survived("mt_analyze", u32s[f].name, U32S[v], mt_analyze(texture, &options, &analysis));
        }
    }
}

static void walk_print(const mt_texture *texture) {
    const struct field doubles[] = {
        FIELD(mt_print_options, scale),        FIELD(mt_print_options, relief_exaggeration),
        FIELD(mt_print_options, base_mm),      FIELD(mt_print_options, max_error_um),
        FIELD(mt_print_options, nozzle_mm),
    };
    for (size_t f = 0; f < sizeof doubles / sizeof doubles[0]; ++f) {
        for (size_t v = 0; v < N_DOUBLES; ++v) {
            mt_print_options options = mt_print_options_default();
            options.max_memory_mib = WALK_BUDGET_MIB;
            *(double *)((char *)&options + doubles[f].offset) = DOUBLES[v];
            mt_solid *solid = NULL;
            mt_status status = mt_print_solid(texture, &options, NULL, NULL, NULL, &solid);
            survived("mt_print_solid", doubles[f].name, DOUBLES[v], status);
            mt_solid_free(solid);
        }
    }
    for (size_t v = 0; v < N_SIZES; ++v) {
        mt_print_options options = mt_print_options_default();
        options.max_memory_mib = WALK_BUDGET_MIB;
        options.max_triangles = SIZES[v];
        mt_solid *solid = NULL;
        survived("mt_print_solid", "max_triangles", (double)SIZES[v],
                 mt_print_solid(texture, &options, NULL, NULL, NULL, &solid));
        mt_solid_free(solid);
    }
}

static void walk_remix(const mt_texture *texture) {
    const struct field grow[] = {FIELD(mt_grow_options, width_mm), FIELD(mt_grow_options, height_mm),
                                 FIELD(mt_grow_options, patch_mm)};
    for (uint32_t method = 0; method < 3; ++method) {
        for (size_t f = 0; f < sizeof grow / sizeof grow[0]; ++f) {
            for (size_t v = 0; v < N_DOUBLES; ++v) {
                mt_grow_options options = mt_grow_options_default();
                options.max_memory_mib = WALK_BUDGET_MIB;
                options.method = method;
                options.width_mm = options.height_mm = 2.0;
                *(double *)((char *)&options + grow[f].offset) = DOUBLES[v];
                mt_texture *grown = NULL;
                survived("mt_remix_grow", grow[f].name, DOUBLES[v], mt_remix_grow(texture, &options, &grown));
                mt_texture_free(grown);
            }
        }
    }
    const struct field targets[] = {
        FIELD(mt_match_targets, sq_um),     FIELD(mt_match_targets, ssk),
        FIELD(mt_match_targets, sku),       FIELD(mt_match_targets, psd_slope),
        FIELD(mt_match_targets, scale),     FIELD(mt_match_targets, stretch),
        FIELD(mt_match_targets, rotate_deg),
    };
    for (size_t f = 0; f < sizeof targets / sizeof targets[0]; ++f) {
        for (size_t v = 0; v < N_DOUBLES; ++v) {
            mt_match_targets options = mt_match_targets_default();
            options.max_memory_mib = WALK_BUDGET_MIB;
            *(double *)((char *)&options + targets[f].offset) = DOUBLES[v];
            mt_texture *steered = NULL;
            survived("mt_remix_match", targets[f].name, DOUBLES[v],
                     mt_remix_match(texture, &options, &steered));
            mt_texture_free(steered);
        }
    }
    const struct field attractor[] = {FIELD(mt_attractor, x_mm), FIELD(mt_attractor, y_mm),
                                      FIELD(mt_attractor, radius_mm)};
    for (size_t f = 0; f < sizeof attractor / sizeof attractor[0]; ++f) {
        for (size_t v = 0; v < N_DOUBLES; ++v) {
            mt_attractor point = {0.0, 0.0, 0.5};
            *(double *)((char *)&point + attractor[f].offset) = DOUBLES[v];
            mt_blend_options options = mt_blend_options_default();
            options.max_memory_mib = WALK_BUDGET_MIB;
            options.t = NAN;
            options.attractors = &point;
            options.attractor_count = 1;
            mt_texture *blended = NULL;
            mt_status status = mt_remix_blend(texture, texture, &options, &blended, NULL);
            survived("mt_remix_blend", attractor[f].name, DOUBLES[v], status);
            /* An attractor at a position or radius that is not finite is refused. */
            if (!isfinite(DOUBLES[v])) {
                EXPECT_TRUE(status == MT_STATUS_PARAMETER && strstr(last_error(), "finite") != NULL);
            }
            mt_texture_free(blended);
        }
    }
    for (size_t v = 0; v < N_DOUBLES; ++v) {
        mt_blend_options options = mt_blend_options_default();
        options.max_memory_mib = WALK_BUDGET_MIB;
        options.t = DOUBLES[v];
        mt_texture *blended = NULL;
        survived("mt_remix_blend", "t", DOUBLES[v], mt_remix_blend(texture, texture, &options, &blended, NULL));
        mt_texture_free(blended);
    }
}

static void walk_mesh(const mt_texture *texture) {
    const struct field doubles[] = {FIELD(mt_mesh_options, relief_exaggeration),
                                    FIELD(mt_mesh_options, base_thickness_mm),
                                    FIELD(mt_mesh_options, max_error_um)};
    const struct field sizes[] = {FIELD(mt_mesh_options, step), FIELD(mt_mesh_options, max_triangles)};
    for (int adaptive = 0; adaptive < 2; ++adaptive) {
        for (size_t f = 0; f < sizeof doubles / sizeof doubles[0]; ++f) {
            for (size_t v = 0; v < N_DOUBLES; ++v) {
                mt_mesh_options options = mt_mesh_options_default();
                options.max_memory_mib = WALK_BUDGET_MIB;
                options.max_error_um = adaptive ? 1.0 : 0.0;
                *(double *)((char *)&options + doubles[f].offset) = DOUBLES[v];
                mt_mesh *mesh = NULL;
                survived("mt_mesh_build", doubles[f].name, DOUBLES[v], mt_mesh_build(texture, &options, &mesh));
                mt_mesh_free(mesh);
            }
        }
        for (size_t f = 0; f < sizeof sizes / sizeof sizes[0]; ++f) {
            for (size_t v = 0; v < N_SIZES; ++v) {
                mt_mesh_options options = mt_mesh_options_default();
                options.max_memory_mib = WALK_BUDGET_MIB;
                options.max_error_um = adaptive ? 1.0 : 0.0;
                *(size_t *)((char *)&options + sizes[f].offset) = SIZES[v];
                mt_mesh *mesh = NULL;
                survived("mt_mesh_build", sizes[f].name, (double)SIZES[v], mt_mesh_build(texture, &options, &mesh));
                mt_mesh_free(mesh);
            }
        }
    }
}

static void walk_displace(const mt_texture *texture) {
    /* A unit cube, outward. */
    static const double xyz[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
    static const uint32_t triangles[] = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                         1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7};
    mt_design design = {xyz, 8, triangles, 12, NULL};
    const struct field doubles[] = {
        FIELD(mt_displace_options, origin_x_mm),   FIELD(mt_displace_options, origin_y_mm),
        FIELD(mt_displace_options, origin_z_mm),   FIELD(mt_displace_options, radius_mm),
        FIELD(mt_displace_options, tile_width_mm), FIELD(mt_displace_options, tile_height_mm),
        FIELD(mt_displace_options, relief_exaggeration), FIELD(mt_displace_options, unit_mm),
    };
    for (uint32_t mapping = 0; mapping < 4; ++mapping) {
        for (size_t f = 0; f < sizeof doubles / sizeof doubles[0]; ++f) {
            for (size_t v = 0; v < N_DOUBLES; ++v) {
                mt_displace_options options = mt_displace_options_default();
                options.max_memory_mib = WALK_BUDGET_MIB;
                options.mapping = mapping;
                options.origin_given = 1;
                options.max_faces = 20000;
                *(double *)((char *)&options + doubles[f].offset) = DOUBLES[v];
                mt_mesh *mesh = NULL;
                mt_displace_report report;
                survived("mt_displace", doubles[f].name, DOUBLES[v],
                         mt_displace(texture, &design, &options, NULL, NULL, NULL, &mesh, &report));
                mt_mesh_free(mesh);
            }
        }
    }
    for (size_t v = 0; v < N_SIZES; ++v) {
        mt_displace_options options = mt_displace_options_default();
        options.max_memory_mib = WALK_BUDGET_MIB;
        options.max_faces = SIZES[v];
        mt_mesh *mesh = NULL;
        mt_displace_report report;
        survived("mt_displace", "max_faces", (double)SIZES[v],
                 mt_displace(texture, &design, &options, NULL, NULL, NULL, &mesh, &report));
        mt_mesh_free(mesh);
    }
}

static void walk_reconstruct(const mt_capture *capture) {
    for (size_t v = 0; v < N_DOUBLES; ++v) {
        mt_reconstruct_options options = mt_reconstruct_options_default();
        options.max_memory_mib = WALK_BUDGET_MIB;
        options.l_filter_mm = DOUBLES[v];
        mt_reconstruction *reconstruction = NULL;
        survived("mt_reconstruct", "l_filter_mm", DOUBLES[v],
                 mt_reconstruct(capture, &options, NULL, NULL, NULL, &reconstruction));
        mt_reconstruction_free(reconstruction);
    }
    for (size_t v = 0; v < N_U32S; ++v) {
        mt_reconstruct_options options = mt_reconstruct_options_default();
        options.max_memory_mib = WALK_BUDGET_MIB;
        options.form = MT_FORM_POLYNOMIAL;
        options.form_degree = U32S[v];
        mt_reconstruction *reconstruction = NULL;
        survived("mt_reconstruct", "form_degree", U32S[v],
                 mt_reconstruct(capture, &options, NULL, NULL, NULL, &reconstruction));
        mt_reconstruction_free(reconstruction);
    }
}

/* A cut-off longer than the field is a parameter error, never an abort. */
static void cut_offs_longer_than_the_field(const mt_capture *capture, const mt_texture *texture) {
    const double long_ones[] = {1e12, 1e300, 1000.0};
    for (size_t v = 0; v < 3; ++v) {
        mt_analysis_options analysis = mt_analysis_options_default();
        analysis.s_filter_mm = long_ones[v];
        mt_analysis out;
        EXPECT(mt_analyze(texture, &analysis, &out), MT_STATUS_PARAMETER, "longer than the field");
        mt_print_options print = mt_print_options_default();
        print.nozzle_mm = long_ones[v];
        mt_solid *solid = NULL;
        EXPECT(mt_print_solid(texture, &print, NULL, NULL, NULL, &solid), MT_STATUS_PARAMETER,
               "longer than the print");
        mt_reconstruct_options reconstruct = mt_reconstruct_options_default();
        reconstruct.l_filter_mm = long_ones[v];
        mt_reconstruction *reconstruction = NULL;
        EXPECT(mt_reconstruct(capture, &reconstruct, NULL, NULL, NULL, &reconstruction), MT_STATUS_PARAMETER,
               "longer than the field");
    }
}

/* The memory budget: refused before the work, naming the amount needed. */
static void budgets(const mt_capture *capture, const mt_texture *texture, const char *scratch) {
    mt_reconstruct_options reconstruct = mt_reconstruct_options_default();
    reconstruct.max_memory_mib = 1;
    mt_reconstruction *reconstruction = NULL;
    EXPECT(mt_reconstruct(capture, &reconstruct, NULL, NULL, NULL, &reconstruction), MT_STATUS_BUDGET,
           "needs about");
    mt_analysis_options analysis = mt_analysis_options_default();
    analysis.max_memory_mib = 1;
    mt_analysis out;
    EXPECT(mt_analyze(texture, &analysis, &out), MT_STATUS_BUDGET, "more than the memory budget of 1 MiB");
    mt_grow_options grow = mt_grow_options_default();
    grow.max_memory_mib = 1;
    mt_texture *grown = NULL;
    EXPECT(mt_remix_grow(texture, &grow, &grown), MT_STATUS_BUDGET, "needs about");
    mt_print_options print = mt_print_options_default();
    print.max_memory_mib = 1;
    mt_solid *solid = NULL;
    EXPECT(mt_print_solid(texture, &print, NULL, NULL, NULL, &solid), MT_STATUS_BUDGET, "needs about");
    char folder[4096];
    snprintf(folder, sizeof folder, "%s/budget-out", scratch);
    mt_export_options export = mt_export_options_default();
    export.max_memory_mib = 1;
    EXPECT(mt_texture_write(texture, folder, &export), MT_STATUS_BUDGET, "needs about");
    /* The process's budget applies to calls without options of their own. */
    mt_set_max_memory_mib(1);
    EXPECT_TRUE(mt_max_memory_mib() <= 1);
    snprintf(folder, sizeof folder, "%s/texture", scratch);
    mt_texture *opened = NULL;
    EXPECT(mt_texture_open(folder, &opened), MT_STATUS_BUDGET, "needs about");
    mt_set_max_memory_mib(0);
    EXPECT_TRUE(mt_max_memory_mib() > 1);
    CHECK(mt_texture_open(folder, &opened));
    mt_texture_free(opened);
}

/* A sample without a date is a parameter error; an export never replaces
 * the library. */
static void library(const char *scratch) {
    char db[4096], folder[4096];
    snprintf(db, sizeof db, "%s/safety.mtlib", scratch);
    snprintf(folder, sizeof folder, "%s/texture", scratch);
    mt_library *library = NULL;
    CHECK(mt_library_create(db, &library));
    mt_library_entry entry = {NULL, "twill", NULL, 0, NULL, "swatch 1", NULL};
    mt_library_added added;
    EXPECT(mt_library_add(library, folder, &entry, &added), MT_STATUS_PARAMETER, "entry.sample");
    entry.sample = NULL;
    entry.date = "2026-03-01";
    EXPECT(mt_library_add(library, folder, &entry, &added), MT_STATUS_PARAMETER, "entry.date");
    entry.date = NULL;
    CHECK(mt_library_add(library, folder, &entry, &added));
    EXPECT(mt_library_export(library, db, MT_LIBRARY_FORMAT_CSV, 1), MT_STATUS_OUTPUT_EXISTS,
           "is an input of this run");
    char wal[4200];
    snprintf(wal, sizeof wal, "%s-wal", db);
    EXPECT(mt_library_export(library, wal, MT_LIBRARY_FORMAT_JSON, 1), MT_STATUS_OUTPUT_EXISTS,
           "is an input of this run");
    mt_library_free(library);
    CHECK(mt_library_open(db, &library));
    size_t count = 0;
    CHECK(mt_library_count(library, &count));
    EXPECT_TRUE(count == 1);
    mt_library_free(library);
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s CAPTURE_DIR SCRATCH_DIR\n", argv[0]);
        return 2;
    }
    mt_capture *capture = NULL;
    CHECK(mt_capture_open(argv[1], &capture));
    mt_reconstruct_options reconstruct = mt_reconstruct_options_default();
    mt_reconstruction *reconstruction = NULL;
    CHECK(mt_reconstruct(capture, &reconstruct, NULL, NULL, NULL, &reconstruction));
    const mt_texture *full = mt_reconstruction_texture(reconstruction);
    if (full == NULL) {
        fprintf(stderr, "no texture: %s\n", last_error());
        return 2;
    }
    char folder[4096];
    snprintf(folder, sizeof folder, "%s/texture", argv[2]);
    mt_export_options export = mt_export_options_default();
    export.mesh_obj = export.mesh_ply = export.mesh_stl = 0;
    CHECK(mt_texture_write(full, folder, &export));
    /* The walks on a 160×120 texture, so that every value runs. */
    mt_texture *small = NULL;
    CHECK(mt_texture_downsample(full, 4, &small));

    cut_offs_longer_than_the_field(capture, full);
    budgets(capture, full, argv[2]);
    library(argv[2]);
    walk_analysis(small);
    walk_print(small);
    walk_remix(small);
    walk_mesh(small);
    walk_displace(small);
    walk_reconstruct(capture);

    mt_texture_free(small);
    mt_reconstruction_free(reconstruction);
    mt_capture_free(capture);
    printf("walked %d calls\n", walked);
    printf("safety: %d checks, %d failures\n", checks, failures);
    return failures == 0 ? 0 : 1;
}
