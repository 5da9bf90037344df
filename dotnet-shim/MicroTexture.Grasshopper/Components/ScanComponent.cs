using System;
using Grasshopper.Kernel;
using Grasshopper.Kernel.Types;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>A component working on one scan from Reconstruct or texture from a remix: the
    /// MicroTexture tab, that input first, and failures shown as runtime messages.</summary>
    public abstract class ScanComponent : GH_Component
    {
        protected ScanComponent(string name, string nickname, string description)
            : base(name, nickname, description, Tab.Name, Tab.Scan)
        {
        }

        protected sealed override void RegisterInputParams(GH_InputParamManager pManager)
        {
            pManager.AddGenericParameter("Scan", "S", Tab.TextureInputDescription, GH_ParamAccess.item);
            RegisterOptions(pManager);
        }

        /// <summary>Inputs after the scan (index 1 on).</summary>
        protected virtual void RegisterOptions(GH_InputParamManager pManager) { }

        protected sealed override void SolveInstance(IGH_DataAccess DA)
        {
            IGH_Goo goo = null;
            if (!DA.GetData(0, ref goo))
            {
                return;
            }
            try
            {
                TextureSource source = TextureSource.Of(goo, "Scan");
                if (source != null)
                {
                    Solve(DA, source);
                }
            }
            catch (Exception error)
            {
                Tab.Report(this, DA.Iteration, error);
            }
        }

        protected abstract void Solve(IGH_DataAccess DA, TextureSource source);
    }
}
