/* Another instrument's file through the C API: opens it as a texture (its spacings from the
 * file, its non-measured points filled), prints its sizes and both spacings, and writes its
 * heights (mm, float32, rows top first) for the harness to compare with the Rust API's. Then
 * the misuse of the same calls: a missing file, a text file named .x3p.
 *
 * Printed: `info\tWIDTH\tHEIGHT\tDX_MM\tDY_MM\tMIN_MM\tMAX_MM`.
 *
 * usage: instrument FILE OUT_DIR */
#include "expect.h"

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s FILE OUT_DIR\n", argv[0]);
        return 2;
    }
    mt_texture *texture = NULL;
    CHECK(mt_texture_open(argv[1], &texture));
    mt_texture_info info;
    CHECK(mt_texture_get_info(texture, &info));
    printf("info\t%zu\t%zu\t%.17g\t%.17g\t%.17g\t%.17g\n", info.width, info.height, info.pixel_size_mm,
           info.pixel_size_y_mm, info.height_min_mm, info.height_max_mm);
    size_t count = info.width * info.height;
    float *heights = checked_malloc(count * sizeof *heights);
    CHECK(mt_texture_copy_height_mm(texture, heights, count));
    write_raw(argv[2], "texture", "height", heights, count * sizeof *heights);
    EXPECT(mt_texture_copy_height_mm(texture, heights, count - 1), MT_STATUS_BUFFER_TOO_SMALL, "needs");
    free(heights);
    mt_texture_free(texture);

    char path[4096];
    snprintf(path, sizeof path, "%s/missing.x3p", argv[2]);
    texture = NULL;
    EXPECT(mt_texture_open(path, &texture), MT_STATUS_IO, "missing.x3p");
    EXPECT_TRUE(texture == NULL);
    snprintf(path, sizeof path, "%s/text.x3p", argv[2]);
    FILE *file = fopen(path, "w");
    EXPECT_TRUE(file != NULL && fputs("not a zip archive\n", file) >= 0 && fclose(file) == 0);
    EXPECT(mt_texture_open(path, &texture), MT_STATUS_FORMAT, "text.x3p");
    EXPECT_TRUE(texture == NULL);
    printf("instrument: %d checks, %d failures\n", checks, failures);
    return failures == 0 ? 0 : 1;
}
