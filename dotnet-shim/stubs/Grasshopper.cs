// Compile-only stub of exactly the Grasshopper API that MicroTexture.Grasshopper uses. Never
// shipped; every body throws. Public members checked against PyPI grasshopper-stubs-typed
// 8.20.25157 (Grasshopper/Kernel/__init__.pyi, Grasshopper/Kernel/Types/__init__.pyi). That
// package omits generic types (GH_TaskCapableComponent<T>, GH_Goo<T>), nested classes
// (GH_Component.GH_InputParamManager, GH_OutputParamManager) and protected members; those are
// checked against McNeel's Grasshopper SDK reference and rhino-developer-samples
// (grasshopper/cs/SampleGhTaskCapable, SampleGhPlatonics).
using System;
using System.Collections;
using System.Collections.Generic;
using System.Drawing;
using System.Threading;
using System.Threading.Tasks;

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
        bool GetData<T>(int index, ref T destination);
        bool SetData(int paramIndex, object data);
        bool SetDataList(int paramIndex, IEnumerable data);
    }

    /// <summary>grasshopper-stubs-typed: InPreSolve, UseTasks properties.</summary>
    public interface IGH_TaskCapableComponent
    {
        bool InPreSolve { get; set; }
        bool UseTasks { get; set; }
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
            public int AddNumberParameter(string name, string nickname, string description, GH_ParamAccess access, double @default) { throw null; }
            public int AddIntegerParameter(string name, string nickname, string description, GH_ParamAccess access, int @default) { throw null; }
            public int AddBooleanParameter(string name, string nickname, string description, GH_ParamAccess access, bool @default) { throw null; }
            public int AddGenericParameter(string name, string nickname, string description, GH_ParamAccess access) { throw null; }
        }

        /// <summary>SDK: GH_Component.GH_OutputParamManager.</summary>
        public class GH_OutputParamManager
        {
            public int AddTextParameter(string name, string nickname, string description, GH_ParamAccess access) { throw null; }
            public int AddNumberParameter(string name, string nickname, string description, GH_ParamAccess access) { throw null; }
            public int AddIntegerParameter(string name, string nickname, string description, GH_ParamAccess access) { throw null; }
            public int AddMeshParameter(string name, string nickname, string description, GH_ParamAccess access) { throw null; }
            public int AddGenericParameter(string name, string nickname, string description, GH_ParamAccess access) { throw null; }
        }
    }

    /// <summary>SDK: public abstract class GH_TaskCapableComponent&lt;T&gt; : GH_Component,
    /// IGH_TaskCapableComponent; TaskList and CancelToken are protected properties, InPreSolve
    /// public; GetSolveResults(IGH_DataAccess, out T) as in SampleGhTaskAreaComponent.cs.</summary>
    public abstract class GH_TaskCapableComponent<T> : GH_Component, IGH_TaskCapableComponent
    {
        protected GH_TaskCapableComponent(string name, string nickname, string description, string category,
            string subCategory) : base(name, nickname, description, category, subCategory) { }

        public bool InPreSolve { get { throw null; } set { } }
        public bool UseTasks { get { throw null; } set { } }
        protected List<Task<T>> TaskList { get { throw null; } }
        protected CancellationToken CancelToken { get { throw null; } }
        protected bool GetSolveResults(IGH_DataAccess data, out T result) { throw null; }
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
    }
}
