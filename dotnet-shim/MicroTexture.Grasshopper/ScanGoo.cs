using System.IO;
using Grasshopper.Kernel.Types;
using MicroTexture.Native;

namespace MicroTexture.Grasshopper
{
    /// <summary>A reconstruction and the folder its maps were written to.</summary>
    public sealed class Scan
    {
        public Reconstruction Reconstruction { get; }
        public string OutputFolder { get; }

        public Scan(Reconstruction reconstruction, string outputFolder)
        {
            Reconstruction = reconstruction;
            OutputFolder = outputFolder;
        }

        public string MapPath(string file) => Path.Combine(OutputFolder, file);
    }

    /// <summary>A Scan travelling along Grasshopper wires.</summary>
    public sealed class ScanGoo : GH_Goo<Scan>
    {
        public ScanGoo(Scan scan) : base(scan) { }

        public override bool IsValid => Value != null;
        public override string TypeName => "MicroTexture scan";
        public override string TypeDescription => "A photometric-stereo reconstruction with its maps on disk";

        // The scan is immutable, so a duplicate may share it.
        public override IGH_Goo Duplicate() => new ScanGoo(Value);

        public override string ToString() => Value == null
            ? "empty scan"
            : Value.Reconstruction.Width + "×" + Value.Reconstruction.Height + " px at "
              + Value.Reconstruction.PixelSizeMm + " mm/px";
    }
}
