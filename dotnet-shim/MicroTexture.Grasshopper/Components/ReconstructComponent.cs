using System;
using System.Threading;
using Grasshopper.Kernel;
using MicroTexture.Native;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>Capture folder → reconstruction, its maps written to a folder cached by the key of
    /// the inputs. Runs in the background, one task per item.</summary>
    public class ReconstructComponent : BackgroundComponent<ReconstructRequest, Scan>
    {
        public ReconstructComponent()
            : base("Reconstruct", "Recon",
                "Reconstructs normals, albedo and height (mm) from a capture folder (capture.json) and writes the maps, once per distinct input.")
        {
        }

        public override Guid ComponentGuid => new Guid("B1F4E1A2-6C0D-4F7B-8E0A-5D9C3A7E2F10");
        protected override System.Drawing.Bitmap Icon => Tab.Icon("Reconstruct");
        protected override int CancelInput => 11;

        protected override void RegisterInputParams(GH_InputParamManager pManager)
        {
            pManager.AddTextParameter("Capture", "C", "Capture folder: capture.json and one image per LED, or only the images with a Profile", GH_ParamAccess.item);
            pManager.AddTextParameter("Profile", "P", "Device profile (profile.json) describing the folder's images; omit to read its capture.json", GH_ParamAccess.item);
            pManager[1].Optional = true;
            pManager.AddTextParameter("Output", "O", "Folder for the maps and meshes (default: a per-user cache folder named by the inputs' hash)", GH_ParamAccess.item);
            pManager[2].Optional = true;
            pManager.AddTextParameter("Solver", "S", "default (the library's, right on glossy and matte materials), least-squares, robust (rejects shadows and highlights), dichromatic (removes highlights by colour), auto (per pixel), or another solver of the library by name", GH_ParamAccess.item, Tab.DefaultSolver);
            pManager.AddTextParameter("Integration", "I", "poisson, frankot-chellappa (textures that tile), weighted-poisson (by confidence) or bilateral (keeps steps)", GH_ParamAccess.item, Tab.Hyphenated(Integration.Poisson));
            pManager.AddBooleanParameter("Remove plane", "Pl", "Subtract the least-squares plane from the height (otherwise only the mean)", GH_ParamAccess.item, false);
            pManager.AddTextParameter("Encoding", "E", "from-capture, srgb or linear: how the images relate to radiance", GH_ParamAccess.item, Tab.Hyphenated(CaptureEncoding.FromCapture));
            pManager.AddTextParameter("Normal map", "N", "open-gl (green up: Rhino, Blender) or direct-x (green down: Unreal, 3ds Max)", GH_ParamAccess.item, Tab.Hyphenated(NormalConvention.OpenGl));
            pManager.AddIntegerParameter("Mesh step", "St", "The written meshes use every Step-th pixel row and column", GH_ParamAccess.item, 1);
            pManager.AddTextParameter("Meshes", "M", "Mesh files to write beside the maps: none, or obj, ply, stl separated by commas (Height Mesh makes Rhino meshes without them)", GH_ParamAccess.item, "none");
            pManager.AddBooleanParameter("Replace", "R", "Replace outputs in Output that other inputs made", GH_ParamAccess.item, false);
            pManager.AddBooleanParameter("Cancel", "X", "Cancels the running reconstructions while true: connect a button", GH_ParamAccess.item, false);
            // After Cancel, so definitions saved before these inputs existed still load.
            pManager.AddTextParameter("Form", "F", "F-operator removed from the stored height, as the analysis removes it: none (only the mean), plane or poly:N (N = 1..10, e.g. poly:2 for the remaining bow of glossy scans)", GH_ParamAccess.item, "none");
            pManager.AddNumberParameter("L-filter", "Lc", "L-filter nesting index λc, mm: wavelengths longer than this are removed from the stored height after the form (ISO 16610-61 Gaussian); 0 for none", GH_ParamAccess.item, 0.0);
            pManager.AddBooleanParameter("Reflectance", "Rf", "Fit the per-pixel specular lobe after the solve: roughness.png, specular.png and orm.png beside the maps (Scan Material's roughness), the albedo as the fitted diffuse colour; takes 10–20 times the default solve", GH_ParamAccess.item, false);
        }

        protected override void RegisterOutputParams(GH_OutputParamManager pManager)
        {
            pManager.AddGenericParameter("Scan", "S", "The reconstruction, for the other MicroTexture components", GH_ParamAccess.item);
            pManager.AddTextParameter("Folder", "F", "The folder of the written outputs", GH_ParamAccess.item);
            pManager.AddTextParameter("Normals", "N", "normals.png: the normal map in the chosen convention", GH_ParamAccess.item);
            pManager.AddTextParameter("Albedo", "A", "albedo.png: colour without shading (sRGB)", GH_ParamAccess.item);
            pManager.AddTextParameter("Height", "H", "height.png: 16-bit height, black and white points from Material", GH_ParamAccess.item);
        }

        protected override ReconstructRequest Read(IGH_DataAccess DA)
        {
            string capture = null, profile = null, output = null, solver = null, integration = null, encoding = null,
                normals = null, meshes = null, form = "none";
            bool removePlane = false, replace = false, reflectance = false;
            double lFilterMm = 0.0;
            int meshStep = 1;
            if (!DA.GetData(0, ref capture))
            {
                return null;
            }
            DA.GetData(1, ref profile);
            DA.GetData(2, ref output);
            DA.GetData(3, ref solver);
            DA.GetData(4, ref integration);
            DA.GetData(5, ref removePlane);
            DA.GetData(6, ref encoding);
            DA.GetData(7, ref normals);
            DA.GetData(8, ref meshStep);
            DA.GetData(9, ref meshes);
            DA.GetData(10, ref replace);
            DA.GetData(12, ref form);
            DA.GetData(13, ref lFilterMm);
            DA.GetData(14, ref reflectance);
            AnalysisOptions heightForm = TextureStatsComponent.ParseForm(form);
            if (meshStep < 1)
            {
                throw new ArgumentException("Mesh step: " + meshStep + "; expected 1 or more");
            }
            return new ReconstructRequest
            {
                CaptureFolder = capture,
                Profile = string.IsNullOrEmpty(profile) ? null : profile,
                OutputFolder = string.IsNullOrEmpty(output) ? null : output,
                Options = new ReconstructOptions
                {
                    Solver = Tab.Solver(solver, "Solver"),
                    Integration = Tab.Option<Integration>(integration, "Integration"),
                    RemovePlane = removePlane,
                    Form = heightForm.Form,
                    FormDegree = heightForm.FormDegree,
                    LFilterMm = lFilterMm,
                    Reflectance = reflectance,
                    Encoding = Tab.Option<CaptureEncoding>(encoding, "Encoding"),
                },
                NormalConvention = Tab.Option<NormalConvention>(normals, "Normal map"),
                Mesh = new MeshOptions { Step = meshStep },
                Meshes = Tab.Named("Meshes", () => MeshFormats.Parse(meshes)),
                Replace = replace,
            };
        }

        protected override string Key(ReconstructRequest request) =>
            request.Key() + " " + request.OutputFolder + " " + request.Replace;

        protected override Scan Work(ReconstructRequest request, Action<string> progress, CancellationToken cancel) =>
            new Scan(request, request.Run((fraction, stage) => progress(stage + " " + (int)(100 * fraction) + " %"), cancel));

        protected override void Show(IGH_DataAccess DA, Scan scan)
        {
            Message = scan.ReusedOutputs ? "cached outputs" : "outputs written";
            DA.SetData(0, new ScanGoo(scan));
            DA.SetData(1, scan.OutputFolder);
            DA.SetData(2, scan.MapPath("normals.png"));
            DA.SetData(3, scan.MapPath("albedo.png"));
            DA.SetData(4, scan.MapPath("height.png"));
        }

        /// <summary>Frees the reconstruction's memory; a ScanGoo still on a wire (a Data Dam,
        /// internalised data) reconstructs it again from the cache on its next use.</summary>
        protected override void Release(Scan scan) => scan.Release();
    }
}
