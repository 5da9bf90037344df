// Compile-only stub of exactly the Grasshopper API that MicroTexture.Grasshopper uses. Never
// shipped; every body throws. Public members checked against PyPI grasshopper-stubs-typed
// 8.20.25157 (Grasshopper/Kernel/__init__.pyi, Grasshopper/Kernel/Types/__init__.pyi). That
// package omits generic types (GH_Goo<T>), nested classes
// (GH_Component.GH_InputParamManager, GH_OutputParamManager) and protected members; those are
// checked against McNeel's Grasshopper SDK reference and rhino-developer-samples
// (grasshopper/cs/SampleGhTaskCapable, SampleGhPlatonics) and developer.rhino3d.com/api/grasshopper.
// GH_IO (a separate GH_IO.dll in Grasshopper's package) is declared here too.
using System;
using System.Collections;
using System.Collections.Generic;
using System.Drawing;
using GH_IO.Serialization;
using Rhino.Geometry;

namespace Grasshopper.Kernel
{
    /// <summary>grasshopper-stubs-typed: item = 0, list = 1, tree = 2.</summary>
    public enum GH_ParamAccess { item = 0, list = 1, tree = 2 }

    /// <summary>grasshopper-stubs-typed: Blank = 0, Warning = 10, Error = 20, Remark = 255.</summary>
    public enum GH_RuntimeMessageLevel { Blank = 0, Warning = 10, Error = 20, Remark = 255 }

    /// <summary>grasshopper-stubs-typed: properties Name, Icon, Description, Id, AuthorName,
    /// AuthorContact, Version of class GH_AssemblyInfo.</summary>
    public abstract class GH_AssemblyInfo
    {
        public virtual string Name { get { throw null; } }
        public virtual Bitmap Icon { get { throw null; } }
        public virtual string Description { get { throw null; } }
        public virtual Guid Id { get { throw null; } }
        public virtual string AuthorName { get { throw null; } }
        public virtual string AuthorContact { get { throw null; } }
        public virtual string Version { get { throw null; } }
    }

    /// <summary>grasshopper-stubs-typed: Optional(self) -> bool with setter.</summary>
    public interface IGH_Param
    {
        bool Optional { get; set; }
    }

    /// <summary>grasshopper-stubs-typed: GetData(self, index: int, destination: T) (C#: ref T),
    /// SetData(self, paramIndex: int, data: object) -> bool.</summary>
    public interface IGH_DataAccess
    {
        /// <summary>grasshopper-stubs-typed: Iteration(self) -> int (property).</summary>
        int Iteration { get; }
        bool GetData<T>(int index, ref T destination);
        /// <summary>SDK (developer.rhino3d.com/api/grasshopper, IGH_DataAccess.GetDataList&lt;T&gt;):
        /// bool GetDataList&lt;T&gt;(int index, List&lt;T&gt; list).</summary>
        bool GetDataList<T>(int index, List<T> list);
        bool SetData(int paramIndex, object data);
        bool SetDataList(int paramIndex, IEnumerable data);
    }

    /// <summary>SDK: GH_DocumentContext, Unknown = 0 … Unlock = 7.</summary>
    public enum GH_DocumentContext { Unknown = 0, None = 1, Open = 2, Close = 3, Loaded = 4, Unloaded = 5, Lock = 6, Unlock = 7 }

    /// <summary>SDK: public class GH_Document.</summary>
    public class GH_Document { }

    /// <summary>SDK: GH_ComponentParamServer.Output, a List&lt;IGH_Param&gt;.</summary>
    public class GH_ComponentParamServer
    {
        public List<IGH_Param> Output { get { throw null; } }
    }

    /// <summary>grasshopper-stubs-typed: AddRuntimeMessage(level, text), ComponentGuid,
    /// Message (get/set). Constructor, Register*Params, SolveInstance and Icon are protected:
    /// checked against SampleGhTaskAreaComponent.cs.</summary>
    public abstract class GH_Component
    {
        protected GH_Component(string name, string nickname, string description, string category,
            string subCategory) { }

        public abstract Guid ComponentGuid { get; }
        protected virtual Bitmap Icon { get { throw null; } }
        public string Message { get { throw null; } set { } }
        public void AddRuntimeMessage(GH_RuntimeMessageLevel level, string text) { }
        /// <summary>SDK: GH_Component.Params (GH_ComponentParamServer).</summary>
        public GH_ComponentParamServer Params { get { throw null; } }
        /// <summary>SDK: protected virtual void BeforeSolveInstance() / AfterSolveInstance().</summary>
        protected virtual void BeforeSolveInstance() { }
        protected virtual void AfterSolveInstance() { }
        /// <summary>SDK: GH_ActiveObject.ExpireSolution(bool recompute), public override of a
        /// virtual; GH_DocumentObject.OnDisplayExpired(bool redraw), OnPingDocument() →
        /// GH_Document; GH_Component overrides RemovedFromDocument(GH_Document) and
        /// DocumentContextChanged(GH_Document, GH_DocumentContext) (public virtual in
        /// GH_DocumentObject).</summary>
        public virtual void ExpireSolution(bool recompute) { }
        public virtual void OnDisplayExpired(bool redraw) { }
        public GH_Document OnPingDocument() { throw null; }
        public virtual void RemovedFromDocument(GH_Document document) { }
        public virtual void DocumentContextChanged(GH_Document document, GH_DocumentContext context) { }
        protected abstract void RegisterInputParams(GH_InputParamManager pManager);
        protected abstract void RegisterOutputParams(GH_OutputParamManager pManager);
        protected abstract void SolveInstance(IGH_DataAccess DA);

        /// <summary>SDK: GH_Component.GH_InputParamManager; each Add*Parameter returns the new
        /// parameter's index; the overload with a default value takes it last.</summary>
        public class GH_InputParamManager
        {
            public IGH_Param this[int index] { get { throw null; } }
            public int AddTextParameter(string name, string nickname, string description, GH_ParamAccess access) { throw null; }
            public int AddTextParameter(string name, string nickname, string description, GH_ParamAccess access, string @default) { throw null; }
            // SDK: AddNumberParameter and AddPointParameter without a default (optional inputs, lists).
            public int AddNumberParameter(string name, string nickname, string description, GH_ParamAccess access) { throw null; }
            public int AddNumberParameter(string name, string nickname, string description, GH_ParamAccess access, double @default) { throw null; }
            public int AddPointParameter(string name, string nickname, string description, GH_ParamAccess access) { throw null; }
            public int AddMeshParameter(string name, string nickname, string description, GH_ParamAccess access) { throw null; }
            public int AddIntegerParameter(string name, string nickname, string description, GH_ParamAccess access, int @default) { throw null; }
            public int AddBooleanParameter(string name, string nickname, string description, GH_ParamAccess access, bool @default) { throw null; }
            public int AddGenericParameter(string name, string nickname, string description, GH_ParamAccess access) { throw null; }
            public int AddPlaneParameter(string name, string nickname, string description, GH_ParamAccess access, Plane @default) { throw null; }
        }

        /// <summary>SDK: GH_Component.GH_OutputParamManager.</summary>
        public class GH_OutputParamManager
        {
            public int AddTextParameter(string name, string nickname, string description, GH_ParamAccess access) { throw null; }
            // SDK: AddNumberParameter and AddPointParameter without a default (optional inputs, lists).
            public int AddNumberParameter(string name, string nickname, string description, GH_ParamAccess access) { throw null; }
            public int AddIntegerParameter(string name, string nickname, string description, GH_ParamAccess access) { throw null; }
            public int AddMeshParameter(string name, string nickname, string description, GH_ParamAccess access) { throw null; }
            public int AddGenericParameter(string name, string nickname, string description, GH_ParamAccess access) { throw null; }
        }
    }
}

namespace Grasshopper.Kernel.Types
{
    /// <summary>grasshopper-stubs-typed: IGH_Goo with IsValid, TypeName, TypeDescription,
    /// Duplicate() -> IGH_Goo, ToString().</summary>
    public interface IGH_Goo
    {
        bool IsValid { get; }
        string TypeName { get; }
        string TypeDescription { get; }
        IGH_Goo Duplicate();
        string ToString();
    }

    /// <summary>SDK: public abstract class GH_Goo&lt;T&gt; : IGH_Goo with a (T) constructor and a
    /// virtual Value property.</summary>
    public abstract class GH_Goo<T> : IGH_Goo
    {
        protected GH_Goo() { }
        protected GH_Goo(T internal_data) { }
        public virtual T Value { get { throw null; } set { } }
        public abstract bool IsValid { get; }
        public abstract string TypeName { get; }
        public abstract string TypeDescription { get; }
        public abstract IGH_Goo Duplicate();
        public abstract override string ToString();
        /// <summary>SDK: GH_Goo&lt;T&gt;.Write(GH_IWriter) and Read(GH_IReader), public virtual
        /// bool (GH_ISerializable; default: true).</summary>
        public virtual bool Write(GH_IWriter writer) { throw null; }
        public virtual bool Read(GH_IReader reader) { throw null; }
    }
}

namespace GH_IO.Serialization
{
    /// <summary>SDK (GH_IO.dll): GH_IWriter.SetString/SetInt32/SetDouble/SetBoolean(string
    /// item_name, value).</summary>
    public interface GH_IWriter
    {
        void SetString(string item_name, string item_value);
        void SetInt32(string item_name, int item_value);
        void SetDouble(string item_name, double item_value);
        void SetBoolean(string item_name, bool item_value);
    }

    /// <summary>SDK (GH_IO.dll): GH_IReader.ItemExists(string name), GetString/GetInt32/
    /// GetDouble/GetBoolean(string item_name).</summary>
    public interface GH_IReader
    {
        bool ItemExists(string name);
        string GetString(string item_name);
        int GetInt32(string item_name);
        double GetDouble(string item_name);
        bool GetBoolean(string item_name);
    }
}
