// A reader of the one TIFF layout the tests compare against: the CLI's height.tiff, a
// little-endian baseline TIFF of one 32-bit float sample per pixel, uncompressed strips.
// Written from the TIFF 6.0 specification, independently of the library's writer.
using System;
using System.IO;

namespace MicroTexture.Native.Tests
{
    internal static class BaselineTiff
    {
        public static float[] ReadFloat32(string path, out int width, out int height)
        {
            byte[] file = File.ReadAllBytes(path);
            if (file[0] != (byte)'I' || file[1] != (byte)'I' || BitConverter.ToUInt16(file, 2) != 42)
            {
                throw new InvalidDataException(path + ": not a little-endian TIFF");
            }
            int ifd = (int)BitConverter.ToUInt32(file, 4);
            int entries = BitConverter.ToUInt16(file, ifd);
            width = height = 0;
            int bits = 0, format = 1, samples = 1, compression = 1, stripCount = 0;
            long offsetsAt = 0, countsAt = 0;
            int offsetType = 0, countType = 0;
            for (int e = 0; e < entries; ++e)
            {
                int at = ifd + 2 + 12 * e;
                int tag = BitConverter.ToUInt16(file, at), type = BitConverter.ToUInt16(file, at + 2);
                int count = (int)BitConverter.ToUInt32(file, at + 4);
                long value = type == 3 ? BitConverter.ToUInt16(file, at + 8) : BitConverter.ToUInt32(file, at + 8);
                switch (tag)
                {
                    case 256: width = (int)value; break;
                    case 257: height = (int)value; break;
                    case 258: bits = (int)value; break;
                    case 259: compression = (int)value; break;
                    case 273: stripCount = count; offsetsAt = count == 1 ? at + 8 : value; offsetType = type; break;
                    case 277: samples = (int)value; break;
                    case 279: countsAt = count == 1 ? at + 8 : value; countType = type; break;
                    case 339: format = (int)value; break;
                }
            }
            if (bits != 32 || format != 3 || samples != 1 || compression != 1)
            {
                throw new InvalidDataException(path + ": expected uncompressed one-channel 32-bit float samples");
            }
            var values = new float[width * height];
            int written = 0;
            for (int s = 0; s < stripCount; ++s)
            {
                long offset = Entry(file, offsetsAt, offsetType, s), bytes = Entry(file, countsAt, countType, s);
                for (long b = 0; b < bytes; b += 4)
                {
                    values[written++] = BitConverter.ToSingle(file, (int)(offset + b));
                }
            }
            if (written != values.Length)
            {
                throw new InvalidDataException(path + ": strips hold " + written + " samples, not " + values.Length);
            }
            return values;
        }

        private static long Entry(byte[] file, long at, int type, int index) =>
            type == 3 ? BitConverter.ToUInt16(file, (int)(at + 2 * index)) : BitConverter.ToUInt32(file, (int)(at + 4 * index));
    }
}
