/* Reconstructs a capture folder and the same images from memory through the C API, writes the
 * maps as raw floats for the harness to compare with the Rust API, meshes the result and prints
 * counts, extents and statistics; writes the outputs into OUT_DIR/outputs (every mesh, step 2)
 * and OUT_DIR/maps_only (no mesh).
 *
 * usage: reconstruct CAPTURE_DIR PROFILE RAW_DIR OUT_DIR
 * PROFILE is a device profile describing CAPTURE_DIR's images; RAW_DIR holds desc.txt ("width height channels count radius_mm height_mm first_azimuth_deg
 * pixel_size_mm") and led_K.raw (8-bit sRGB samples, rows packed). */
#include <float.h>
#include <string.h>

#include "common.h"

/* Writes `count` floats to `path` as raw native-endian bytes. */
static void write_floats(const char *path, const float *values, size_t count) {
    FILE *file = fopen(path, "wb");
    if (file == NULL || fwrite(values, sizeof *values, count, file) != count || fclose(file) != 0) {
        fprintf(stderr, "cannot write %s\n", path);
        exit(2);
    }
}

static void on_progress(void *user_data, double fraction, const char *stage) {
    int *calls = user_data;
    ++*calls;
    printf("progress %.2f %s\n", fraction, stage);
}

static void write_maps(const mt_texture *texture, const char *out_dir, const char *tag) {
    mt_texture_info info;
    CHECK(mt_texture_get_info(texture, &info));
    size_t pixels = info.width * info.height;
    float *values = checked_malloc(3 * pixels * sizeof(float));
    char path[4096];
    CHECK(mt_texture_copy_height_mm(texture, values, pixels));
    snprintf(path, sizeof path, "%s/%s_height.f32", out_dir, tag);
    write_floats(path, values, pixels);
    CHECK(mt_texture_copy_normals(texture, values, 3 * pixels));
    snprintf(path, sizeof path, "%s/%s_normals.f32", out_dir, tag);
    write_floats(path, values, 3 * pixels);
    CHECK(mt_texture_copy_albedo(texture, values, 3 * pixels));
    snprintf(path, sizeof path, "%s/%s_albedo.f32", out_dir, tag);
    write_floats(path, values, 3 * pixels);
    free(values);
    printf("%s size %zu %zu pixel_size_mm %.17g height_mm %.9g %.9g\n", tag, info.width,
           info.height, info.pixel_size_mm, info.height_min_mm, info.height_max_mm);
}

/* The images of RAW_DIR as a memory capture, rows padded to test the stride. */
static mt_capture *capture_from_memory(const char *raw_dir) {
    char path[4096];
    snprintf(path, sizeof path, "%s/desc.txt", raw_dir);
    FILE *file = fopen(path, "r");
    size_t width, height, channels, count;
    mt_ring ring;
    double pixel_size_mm;
    if (file == NULL || fscanf(file, "%zu %zu %zu %zu %lf %lf %lf %lf", &width, &height, &channels,
                               &count, &ring.radius_mm, &ring.height_mm, &ring.first_azimuth_deg,
                               &pixel_size_mm) != 8) {
        fprintf(stderr, "cannot read %s\n", path);
        exit(2);
    }
    fclose(file);
    ring.count = count;
    mt_image *images = read_raw_images(raw_dir, width, height, channels, count);
    mt_capture_desc desc = {.images = images, .image_count = count, .dark = NULL,
                            .pixel_size_mm = pixel_size_mm, .encoding = MT_ENCODING_SRGB,
                            .lights = {.model = MT_LIGHT_MODEL_RING, .ring = ring}};
    mt_capture *capture = NULL;
    CHECK(mt_capture_from_memory(&desc, &capture));
    /* The capture holds copies: the caller's memory can go at once. */
    free_raw_images(images, count);
    return capture;
}

static void print_mesh(const mt_texture *texture, size_t step, double base_thickness_mm) {
    mt_mesh_options options = mt_mesh_options_default();
    options.step = step;
    options.base_thickness_mm = base_thickness_mm;
    mt_mesh *mesh = NULL;
    CHECK(mt_mesh_build(texture, &options, &mesh));
    mt_mesh_info info;
    CHECK(mt_mesh_get_info(mesh, &info));
    float *vertices = checked_malloc(3 * info.vertex_count * sizeof(float));
    float *uvs = checked_malloc(2 * info.vertex_count * sizeof(float));
    unsigned char *colors = checked_malloc(3 * info.vertex_count);
    uint32_t *triangles = checked_malloc(3 * info.triangle_count * sizeof(uint32_t));
    CHECK(mt_mesh_copy_vertices_mm(mesh, vertices, 3 * info.vertex_count));
    CHECK(mt_mesh_copy_uvs(mesh, uvs, 2 * info.vertex_count));
    CHECK(mt_mesh_copy_colors(mesh, colors, 3 * info.vertex_count));
    CHECK(mt_mesh_copy_triangles(mesh, triangles, 3 * info.triangle_count));
    float lo[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, hi[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
    float uv_lo[2] = {FLT_MAX, FLT_MAX}, uv_hi[2] = {-FLT_MAX, -FLT_MAX};
    for (size_t v = 0; v < info.vertex_count; ++v) {
        for (int axis = 0; axis < 3; ++axis) {
            float x = vertices[3 * v + axis];
            lo[axis] = x < lo[axis] ? x : lo[axis];
            hi[axis] = x > hi[axis] ? x : hi[axis];
        }
        for (int axis = 0; axis < 2; ++axis) {
            float u = uvs[2 * v + axis];
            uv_lo[axis] = u < uv_lo[axis] ? u : uv_lo[axis];
            uv_hi[axis] = u > uv_hi[axis] ? u : uv_hi[axis];
        }
    }
    uint32_t max_index = 0;
    for (size_t i = 0; i < 3 * info.triangle_count; ++i) {
        max_index = triangles[i] > max_index ? triangles[i] : max_index;
    }
    unsigned long color_sum = 0;
    for (size_t i = 0; i < 3 * info.vertex_count; ++i) {
        color_sum += colors[i];
    }
    printf("mesh step %zu base_mm %g vertices %zu triangles %zu max_index %u "
           "min_mm %.9g %.9g %.9g max_mm %.9g %.9g %.9g uv %.9g %.9g %.9g %.9g mean_color %.6g\n",
           step, base_thickness_mm, info.vertex_count, info.triangle_count, (unsigned)max_index,
           lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], uv_lo[0], uv_lo[1], uv_hi[0], uv_hi[1],
           (double)color_sum / (3.0 * (double)info.vertex_count));
    free(vertices);
    free(uvs);
    free(colors);
    free(triangles);
    mt_mesh_free(mesh);
}

static void print_statistics(const mt_texture *texture, uint32_t map, const char *name) {
    mt_texture_statistics stats;
    CHECK(mt_texture_map_statistics(texture, map, &stats));
    uint64_t total = 0;
    for (size_t bin = 0; bin < MT_HISTOGRAM_BINS; ++bin) {
        total += stats.histogram[bin];
    }
    printf("stats %s mean %.17g std_dev %.17g skewness %.17g uniformity %.17g entropy_bits %.17g "
           "range %.17g %.17g count %llu\n",
           name, stats.mean, stats.std_dev, stats.skewness, stats.uniformity, stats.entropy_bits,
           stats.histogram_min, stats.histogram_max, (unsigned long long)total);
}

int main(int argc, char **argv) {
    if (argc != 5) {
        fprintf(stderr, "usage: %s CAPTURE_DIR PROFILE RAW_DIR OUT_DIR\n", argv[0]);
        return 2;
    }
    const char *capture_dir = argv[1], *profile = argv[2], *raw_dir = argv[3], *out_dir = argv[4];
    if (strcmp(mt_version(), MT_VERSION) != 0) {
        fprintf(stderr, "library %s, header %s\n", mt_version(), MT_VERSION);
        return 1;
    }
    printf("version %s\n", mt_version());

    mt_capture *capture = NULL;
    CHECK(mt_capture_open(capture_dir, &capture));
    mt_capture_info capture_info;
    CHECK(mt_capture_get_info(capture, &capture_info));
    printf("capture %zu %zu images %zu pixel_size_mm %.17g\n", capture_info.width,
           capture_info.height, capture_info.image_count, capture_info.pixel_size_mm);

    mt_reconstruct_options options = mt_reconstruct_options_default();
    int progress_calls = 0;
    const int32_t cancel = 0;
    mt_reconstruction *reconstruction = NULL;
    CHECK(mt_reconstruct(capture, &options, on_progress, &progress_calls, &cancel, &reconstruction));
    /* The reconstruction keeps what it needs of the capture. */
    mt_capture_free(capture);
    printf("progress_calls %d\n", progress_calls);
    write_maps(mt_reconstruction_texture(reconstruction), out_dir, "folder");

    /* The same images through a device profile, and with the encoding overridden. */
    mt_capture *profiled = NULL;
    CHECK(mt_capture_open_with_profile(capture_dir, profile, &profiled));
    mt_reconstruction *from_profile = NULL;
    CHECK(mt_reconstruct(profiled, &options, NULL, NULL, NULL, &from_profile));
    write_maps(mt_reconstruction_texture(from_profile), out_dir, "profile");
    mt_reconstruction_free(from_profile);
    mt_reconstruct_options linear = mt_reconstruct_options_default();
    linear.encoding = MT_ENCODING_LINEAR;
    mt_reconstruction *as_linear = NULL;
    CHECK(mt_reconstruct(profiled, &linear, NULL, NULL, NULL, &as_linear));
    write_maps(mt_reconstruction_texture(as_linear), out_dir, "linear");
    mt_reconstruction_free(as_linear);
    mt_reconstruct_options robust = mt_reconstruct_options_default();
    robust.solver = "robust";
    robust.integration = MT_INTEGRATION_WEIGHTED_POISSON;
    mt_reconstruction *robustly = NULL;
    CHECK(mt_reconstruct(profiled, &robust, NULL, NULL, NULL, &robustly));
    write_maps(mt_reconstruction_texture(robustly), out_dir, "robust");
    mt_reconstruction_free(robustly);
    /* The height levelled as the analysis levels it: a quadratic form, then a 2 mm L-filter. */
    mt_reconstruct_options levelled = mt_reconstruct_options_default();
    levelled.form = MT_FORM_POLYNOMIAL;
    levelled.form_degree = 2;
    levelled.l_filter_mm = 2.0;
    mt_reconstruction *level = NULL;
    CHECK(mt_reconstruct(profiled, &levelled, NULL, NULL, NULL, &level));
    write_maps(mt_reconstruction_texture(level), out_dir, "levelled");
    mt_reconstruction_free(level);
    mt_capture_free(profiled);

    mt_capture *memory = capture_from_memory(raw_dir);
    mt_reconstruction *from_memory = NULL;
    CHECK(mt_reconstruct(memory, &options, NULL, NULL, NULL, &from_memory));
    write_maps(mt_reconstruction_texture(from_memory), out_dir, "memory");
    mt_reconstruction_free(from_memory);
    mt_capture_free(memory);

    print_mesh(mt_reconstruction_texture(reconstruction), 1, 0.0);
    print_mesh(mt_reconstruction_texture(reconstruction), 4, 0.5);
    print_statistics(mt_reconstruction_texture(reconstruction), MT_MAP_HEIGHT_MM, "height");
    print_statistics(mt_reconstruction_texture(reconstruction), MT_MAP_ALBEDO_GREY, "albedo_grey");

    char outputs[4096];
    snprintf(outputs, sizeof outputs, "%s/outputs", out_dir);
    mt_export_options export_options = mt_export_options_default();
    export_options.mesh.step = 2;
    export_options.mesh.max_error_um = 0.0; /* the grid of every second pixel */
    CHECK(mt_write_outputs(reconstruction, outputs, &export_options));
    /* The maps only: no mesh is built or written. */
    snprintf(outputs, sizeof outputs, "%s/maps_only", out_dir);
    export_options = mt_export_options_default();
    export_options.mesh_obj = 0;
    export_options.mesh_ply = 0;
    export_options.mesh_stl = 0;
    CHECK(mt_write_outputs(reconstruction, outputs, &export_options));
    /* A selection in the command line's --outputs form, narrowed by a mesh flag. */
    snprintf(outputs, sizeof outputs, "%s/selected", out_dir);
    export_options = mt_export_options_default();
    export_options.outputs = "height.tiff,meshes,-analysis";
    export_options.mesh_ply = 0;
    CHECK(mt_write_outputs(reconstruction, outputs, &export_options));
    mt_reconstruction_free(reconstruction);
    printf("done\n");
    return 0;
}
